// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One sample of a gyro's dither-free angle, from a pick-off crossing or from the edges alone.
#include <cstddef>
#include <cstdint>

namespace rlgc {

/// The gyro's phase at an instant of zero dither angle (a pick-off zero crossing), or the
/// dither-free phase the edges' fit gives at a half cycle's midpoint (no pick-off).
struct AngleSample {
  std::size_t gyro = 0;
  double time_s = 0.0;
  double uncompensated_rad = 0.0;  ///< ψ, phase of the beat
  double compensated_rad = 0.0;    ///< ψ − Σ applied steps
  bool after_reset = false;        ///< continuity with the previous sample is broken
  std::uint64_t segment = 0;       ///< resets before it (the turnarounds' segment numbering)
};

}  // namespace rlgc
