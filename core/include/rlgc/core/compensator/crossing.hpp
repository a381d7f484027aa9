// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A decoded crossing: the instant ψ passed a known level. Levels are exact (the comparator
// switching phase); only the time is measured, to the card's clock.
#include <cstdint>

namespace rlgc {

struct Crossing {
  double time_s = 0.0;
  std::int64_t level = 0;  ///< ψ = level · phase step (mod 2π absolute, see the decoder)
};

}  // namespace rlgc
