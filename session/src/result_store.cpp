// SPDX-License-Identifier: GPL-3.0-or-later
#include "result_store.hpp"

#include <algorithm>

namespace rlgc::session::detail {
namespace {

constexpr double kTrimSlack = 1.5;  // trim once the oldest is this many histories back

/// Drops the elements older than `keep_from_s` once the oldest is older than `trim_before_s`.
template <typename T>
bool trim_front(std::vector<T>& v, double keep_from_s, double trim_before_s) {
  if (v.empty() || v.front().time_s >= trim_before_s) return false;
  const auto first_kept = std::find_if(v.begin(), v.end(), [&](const T& x) { return x.time_s >= keep_from_s; });
  v.erase(v.begin(), first_kept);
  return true;
}

}  // namespace

ResultStore::ResultStore(std::size_t compensators, std::size_t gyros, double history_s)
    : results_(compensators, std::vector<GyroResults>(gyros)), truth_(gyros), history_s_(history_s) {}

void ResultStore::add(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                      std::span<const AngleSample> angles) {
  std::vector<GyroResults>& per_gyro = results_[compensator];
  for (const TurnaroundRecord& t : turns) per_gyro[t.gyro].turns.push_back(t);
  for (const AngleSample& a : angles) per_gyro[a.gyro].angles.push_back(a);
}

void ResultStore::add_truth(std::span<const TurnaroundTruth> truth) {
  for (const TurnaroundTruth& t : truth) {
    if (t.gyro < truth_.size()) truth_[t.gyro].push_back(t);
  }
}

void ResultStore::trim(double now_s) {
  if (!(history_s_ > 0.0)) return;
  const double keep_from = now_s - history_s_;
  const double trim_before = now_s - kTrimSlack * history_s_;
  for (auto& per_gyro : results_) {
    for (GyroResults& g : per_gyro) {
      const bool a = trim_front(g.turns, keep_from, trim_before);
      const bool b = trim_front(g.angles, keep_from, trim_before);
      trimmed_ = trimmed_ || a || b;
    }
  }
  for (auto& t : truth_) trimmed_ = trim_front(t, keep_from, trim_before) || trimmed_;
}

}  // namespace rlgc::session::detail
