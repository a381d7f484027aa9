// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/paced_source.hpp"

#include <algorithm>
#include <thread>

namespace rlgc {

bool PacedSource::read(EventBlock& block) {
  if (!started_) {
    start_ = std::chrono::steady_clock::now();
    started_ = true;
  }
  if (!inner_.read(block)) return false;
  const double wall_s = info().clock.seconds(block.complete_until_tick) / speed_;
  const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(wall_s));
  const auto now = std::chrono::steady_clock::now();
  if (due > now) {
    std::this_thread::sleep_until(due);
  } else {
    max_lag_s_ = std::max(max_lag_s_, std::chrono::duration<double>(now - due).count());
  }
  return true;
}

}  // namespace rlgc
