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
  /// Feeds one decoded crossing; returns how many crossings the run it closes releases
  /// (0, 1, or a pair whose second is a reversal), read with released(i). Scalars, not an
  /// aggregate: a returned struct of crossings cost the per-crossing path a store-forwarding
  /// stall (compensation ran at 80 M events/s instead of 124 with the paper estimator).
  int feed(const Crossing& c) {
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
    const int released = flush();
    level_ = c.level;
    first_s_ = last_s_ = c.time_s;
    count_ = 1;
    widest_gap_s_ = -1.0;
    return released;
  }

  /// Releases the held run (feed does when a crossing at another level closes it; a caller
  /// may at the end of a stream); returns how many crossings it released.
  int flush() {
    int released = 0;
    out_level_ = level_;
    if (count_ == 1) {
      out_s_[0] = first_s_;
      released = 1;
    } else if (count_ == 2) {
      out_s_[0] = first_s_;
      out_s_[1] = last_s_;
      released = 2;
    } else if (count_ % 2 == 1) {
      out_s_[0] = 0.5 * (first_s_ + last_s_);
      folded_ += count_ - 1;
      released = 1;
    } else if (count_ > 0) {
      out_s_[0] = 0.5 * (first_s_ + gap_start_s_);
      out_s_[1] = 0.5 * (gap_end_s_ + last_s_);
      folded_ += count_ - 2;
      released = 2;
    }
    count_ = 0;
    return released;
  }

  /// The i-th crossing the last feed or flush released.
  [[nodiscard]] Crossing released(int i) const { return Crossing{out_s_[i == 0 ? 0 : 1], out_level_}; }

  /// Drops the held run (continuity broke: its levels belong to the old count).
  void reset() { count_ = 0; }

  /// Crossings folded away since construction.
  [[nodiscard]] std::uint64_t folded() const { return folded_; }

 private:
  std::int64_t level_ = 0;
  std::uint64_t count_ = 0;  // crossings in the held run
  double first_s_ = 0.0;
  double last_s_ = 0.0;
  double widest_gap_s_ = -1.0;
  double gap_start_s_ = 0.0;
  double gap_end_s_ = 0.0;
  double out_s_[2] = {0.0, 0.0};
  std::int64_t out_level_ = 0;
  std::uint64_t folded_ = 0;
};

}  // namespace rlgc
