// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A Gaussian random walk for the slow drift of a lock-in constant: W(0) = 0, an independent
// increment σ·√Δ·z on every knot j·Δ, linear between knots (so the integrator sees a
// continuous, piecewise-smooth forcing). Increments are keyed by (seed, knot), so the walk does
// not depend on how a run is cut into calls; evaluation is sequential in time, caching the
// knots around the latest request (any earlier time is recomputed from the start).
#include <array>
#include <cstdint>

namespace rlgc::sim {

/// Knot spacing of the drift walks: far slower than a dither cycle (2.5 ms), far faster than
/// any drift the compensator can follow.
inline constexpr double kDriftKnot_s = 0.01;

class DriftWalk {
 public:
  DriftWalk() = default;
  /// sigma_per_rt_s: RMS of W after one second.
  DriftWalk(double sigma_per_rt_s, std::uint64_t seed);

  [[nodiscard]] double at(double t_s) const;
  [[nodiscard]] bool active() const { return step_ != 0.0; }

 private:
  void restart() const;
  void advance() const;

  double step_ = 0.0;  // σ·√Δ
  std::uint64_t seed_ = 0;
  // W at knots base_, base_ + 1, base_ + 2.
  mutable std::int64_t base_ = 0;
  mutable std::array<double, 3> knots_{};
};

}  // namespace rlgc::sim
