// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/result_collector.hpp"

namespace rlgc::session {

void ResultCollector::on_start(const SessionStart& start) {
  results_.assign(start.compensators.size(), std::vector<GyroResults>(start.gyros.size()));
  truth_.assign(start.gyros.size(), {});
}

void ResultCollector::on_block(const EventBlock& block) {
  for (const TurnaroundTruth& t : block.turnarounds) {
    if (t.gyro < truth_.size()) truth_[t.gyro].push_back(t);
  }
}

void ResultCollector::on_results(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                                 std::span<const AngleSample> angles) {
  std::vector<GyroResults>& per_gyro = results_[compensator];
  for (const TurnaroundRecord& t : turns) per_gyro[t.gyro].turns.push_back(t);
  for (const AngleSample& a : angles) per_gyro[a.gyro].angles.push_back(a);
}

}  // namespace rlgc::session
