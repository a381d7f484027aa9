// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A decoded crossing: the instant ψ passed a known level. Levels are exact (the comparator
// switching phase); only the time is measured, to the card's clock.
#include <cstdint>

namespace rlgc {

/// Levels a fringe holds: four in quadrature (A's two and B's two), two with one comparator.
inline constexpr int kMaxLevelsPerFringe = 4;

/// A level's place in its fringe, 0 … levels_per_fringe − 1 (levels are absolute mod 2π, so
/// this names the comparator and edge that made it).
constexpr int level_in_fringe(std::int64_t level, int levels_per_fringe) {
  const auto p = static_cast<std::int64_t>(levels_per_fringe);
  return static_cast<int>(((level % p) + p) % p);
}

struct Crossing {
  double time_s = 0.0;
  std::int64_t level = 0;  ///< ψ = level · phase step (mod 2π absolute, see the decoder)
};

}  // namespace rlgc
