#pragma once
// A source run through the compensator, keeping what the summary needs: the composition
// every session command shares (source → events → compensator → turnarounds, angles).
#include <functional>
#include <vector>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/core/truth.hpp"
#include "rlgc/core/event_source.hpp"

namespace rlgc::cli {

struct GyroSession {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  std::vector<TurnaroundTruth> truth;
  std::uint64_t events = 0;
};

struct SessionResult {
  std::vector<GyroSession> gyros;
  bool trimmed = false;  ///< history_s dropped the oldest results (they describe the last history_s)
  std::uint64_t events = 0;
  std::uint64_t gaps = 0;
  double wall_s = 0.0;
};

/// Reads the source to its end. `progress` (may be empty) is called after every block with
/// the card time reached and the results so far (the live view); `sink` (may be empty) gets
/// every block before it is compensated (the recorder).
using ProgressFn = std::function<void(double card_s, const SessionResult& so_far)>;
/// `history_s` > 0 keeps only about the last history_s of card time of turnarounds, angles
/// and truth per gyro (between 1 and 1.5 × history_s: trimmed in batches), so a session of
/// any length runs in bounded memory; 0 keeps everything.
SessionResult run_compensated(EventSource& source, Compensator& compensator, const ProgressFn& progress,
                              const std::function<void(const EventBlock&)>& sink = {}, double history_s = 0.0);

}  // namespace rlgc::cli
