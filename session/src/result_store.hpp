// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The results a session keeps for its live figures and summary: per compensator and gyro
// the turnaround records and dither-free angle samples, per gyro the simulator's truth.
// With a history of S seconds only the last S…1.5·S of card time is kept (trimmed in
// batches, O(1) amortised), so a session of any length runs in bounded memory.
#include <cstdint>
#include <span>
#include <vector>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/truth.hpp"

namespace rlgc::session::detail {

struct GyroResults {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
};

class ResultStore {
 public:
  ResultStore(std::size_t compensators, std::size_t gyros, double history_s);

  void add(std::size_t compensator, std::span<const TurnaroundRecord> turns, std::span<const AngleSample> angles);
  void add_truth(std::span<const TurnaroundTruth> truth);
  /// Drops what is older than the history at card time `now_s`.
  void trim(double now_s);

  [[nodiscard]] const GyroResults& results(std::size_t compensator, std::size_t gyro) const {
    return results_[compensator][gyro];
  }
  [[nodiscard]] const std::vector<TurnaroundTruth>& truth(std::size_t gyro) const { return truth_[gyro]; }
  /// Something was dropped: the figures describe the last history_s only.
  [[nodiscard]] bool trimmed() const { return trimmed_; }
  [[nodiscard]] double history_s() const { return history_s_; }

 private:
  std::vector<std::vector<GyroResults>> results_;  // [compensator][gyro]
  std::vector<std::vector<TurnaroundTruth>> truth_;
  double history_s_;
  bool trimmed_ = false;
};

}  // namespace rlgc::session::detail
