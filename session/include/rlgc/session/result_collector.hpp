// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// An observer that keeps every result of a session: each compensator's turnarounds and
// angle samples per gyro, and the simulator's truth. For studies and tests that need the
// raw records (Fig. 9: estimated vs true step), not only the summary.
#include <vector>

#include "rlgc/core/truth.hpp"
#include "rlgc/session/session_observer.hpp"

namespace rlgc::session {

class ResultCollector final : public SessionObserver {
 public:
  struct GyroResults {
    std::vector<TurnaroundRecord> turns;
    std::vector<AngleSample> angles;
  };

  [[nodiscard]] std::string_view name() const override { return "result collector"; }
  void on_start(const SessionStart& start) override;
  void on_block(const EventBlock& block) override;
  void on_results(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                  std::span<const AngleSample> angles) override;

  /// [compensator][gyro]
  [[nodiscard]] const std::vector<std::vector<GyroResults>>& results() const { return results_; }
  /// [gyro]: the simulator's turnarounds (empty for a real gyro)
  [[nodiscard]] const std::vector<std::vector<TurnaroundTruth>>& truth() const { return truth_; }

 private:
  std::vector<std::vector<GyroResults>> results_;
  std::vector<std::vector<TurnaroundTruth>> truth_;
};

}  // namespace rlgc::session
