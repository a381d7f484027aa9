// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Collapses comparator chatter before the crossings reach the turnaround fit.
//
// A comparator without enough hysteresis toggles several times while detector noise carries
// its input back and forth across the threshold: one crossing of a level arrives as a run of
// 2k+1 crossings at that level, and the turnaround's vertex pair as a run of 2k+2. Fitted as
// they come, every such run puts several crossings at one level into the window, at times
// spread over the noise's dwell — at 3 % noise without hysteresis the model then learned six
// times the true Ω_L and compensated 12× worse than doing nothing.
//
// A run is a maximal sequence of consecutive crossings at one level (the decoder's
// reversals). Its parity is physics: an odd run is one net crossing, an even run is the
// phase coming back (a turnaround with its vertex near that level). So:
//   - runs of 1 and 2 pass unchanged (a clean crossing; a clean turnaround's vertex pair);
//   - an odd run of 3 or more becomes one crossing, at the midpoint of its first and last
//     crossing (where a symmetric noise's toggles centre on the true crossing);
//   - an even run of 4 or more becomes the pair, split at its longest quiet interval (the
//     vertex, where the phase was farthest from the level), each side at its own midpoint.
// A run is known to be over only when a crossing at another level arrives: the filter holds
// one run back.
#include <cstdint>

#include "rlgc/core/compensator/crossing.hpp"

namespace rlgc {

class ChatterFilter {
 public:
  /// Feeds one decoded crossing; `deliver(const Crossing&, bool reversal)` receives the
  /// crossings of the run this one closes (none, one, or a pair whose second is a reversal).
  /// Returns how many crossings of that run were folded away.
  template <class Deliver>
  std::uint64_t feed(const Crossing& c, Deliver&& deliver) {
    if (count_ > 0 && c.level == level_) {
      const double gap_s = c.time_s - last_s_;
      if (gap_s > widest_gap_s_) {
        widest_gap_s_ = gap_s;
        gap_start_s_ = last_s_;
        gap_end_s_ = c.time_s;
      }
      last_s_ = c.time_s;
      ++count_;
      return 0;
    }
    const std::uint64_t folded = flush(deliver);
    level_ = c.level;
    first_s_ = last_s_ = c.time_s;
    count_ = 1;
    widest_gap_s_ = -1.0;
    return folded;
  }

  /// Delivers the held run (at the end of a stream); returns how many of its crossings it folded.
  template <class Deliver>
  std::uint64_t flush(Deliver&& deliver) {
    std::uint64_t folded = 0;
    if (count_ == 0) return folded;
    if (count_ == 1) {
      deliver(Crossing{first_s_, level_}, false);
    } else if (count_ == 2) {
      deliver(Crossing{first_s_, level_}, false);
      deliver(Crossing{last_s_, level_}, true);
    } else if (count_ % 2 == 1) {
      deliver(Crossing{0.5 * (first_s_ + last_s_), level_}, false);
      folded = count_ - 1;
    } else {
      deliver(Crossing{0.5 * (first_s_ + gap_start_s_), level_}, false);
      deliver(Crossing{0.5 * (gap_end_s_ + last_s_), level_}, true);
      folded = count_ - 2;
    }
    count_ = 0;
    return folded;
  }

  /// Drops the held run (continuity broke: its levels belong to the old count).
  void reset() { count_ = 0; }

 private:
  std::int64_t level_ = 0;
  std::uint64_t count_ = 0;  // crossings in the held run
  double first_s_ = 0.0;
  double last_s_ = 0.0;
  double widest_gap_s_ = -1.0;
  double gap_start_s_ = 0.0;
  double gap_end_s_ = 0.0;
};

}  // namespace rlgc
