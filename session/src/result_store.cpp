// SPDX-License-Identifier: GPL-3.0-or-later
#include "result_store.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc::session::detail {

void AngleSeries::add(const AngleSample& s) {
  if (seen_++ % stride_ != 0) return;
  points_.push_back(s);
  if (points_.size() <= kPoints) return;
  // Full: keep every other point and take every other sample from now on.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points_.size(); i += 2) points_[kept++] = points_[i];
  points_.resize(kept);
  stride_ *= 2;
}

GyroResults::GyroResults(double k, double fd, bool with_truth, const std::string& spill_dir,
                         std::uint64_t settle)
    : settle_turnarounds(settle),
      allan_uncompensated(k, false, std::make_unique<FilePhaseStore>(spill_dir)),
      allan_compensated(k, true, std::make_unique<FilePhaseStore>(spill_dir)) {
  if (with_truth) truth.emplace(k, fd);
}

ResultStore::ResultStore(const std::vector<std::vector<GyroSetup>>& gyros, std::size_t gyro_count,
                         const std::string& spill_dir)
    : truth_(gyro_count), scratch_turns_(gyro_count) {
  for (const auto& per_gyro : gyros) {
    auto& row = results_.emplace_back();
    for (const GyroSetup& g : per_gyro) {
      row.push_back(std::make_unique<GyroResults>(g.k_fringes_per_rad, g.dither_freq_hz, g.with_truth, spill_dir,
                                                     g.settle_turnarounds));
    }
  }
}

void ResultStore::add(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                      std::span<const AngleSample> angles) {
  auto& per_gyro = results_[compensator];
  for (auto& v : scratch_turns_) v.clear();
  for (const TurnaroundRecord& t : turns) {
    GyroResults& r = *per_gyro[t.gyro];
    ++r.turns;
    const double latency = t.known_at_s - t.time_s;
    r.latency_sum_s += latency;
    r.latency_max_s = std::max(r.latency_max_s, latency);
    r.learning_now = t.learning;
    r.health_now = t.model_health;
    r.since_learning = t.learning ? 0 : r.since_learning + 1;
    if (t.learning || r.since_learning > r.settle_turnarounds) {
      ++r.health[static_cast<std::size_t>(t.model_health)];
      if (std::isfinite(t.model_weight)) r.model_weight_sum += t.model_weight;
    }
    if (t.learning && t.time_s > r.learning_end_s) {
      // Both angles leave out the learning phase (the figures describe the steady state).
      r.learning_end_s = t.time_s;
      r.allan_uncompensated.set_start(t.time_s);
      r.allan_compensated.set_start(t.time_s);
    }
    if (r.truth) scratch_turns_[t.gyro].push_back(t);
  }
  for (std::size_t g = 0; g < per_gyro.size(); ++g) {
    if (per_gyro[g]->truth && !scratch_turns_[g].empty()) per_gyro[g]->truth->add_turns(scratch_turns_[g]);
  }
  for (const AngleSample& a : angles) {
    GyroResults& r = *per_gyro[a.gyro];
    ++r.angles;
    if (!r.first_angle) r.first_angle = a;
    r.last_angle = a;
    r.series.add(a);
    r.allan_uncompensated.add(a);
    r.allan_compensated.add(a);
  }
  for (auto& r : per_gyro) {
    if (r->allan_uncompensated.pending() >= kAllanUpdateEvery) r->allan_uncompensated.update(kLiveCatchUp_samples);
    if (r->allan_compensated.pending() >= kAllanUpdateEvery) r->allan_compensated.update(kLiveCatchUp_samples);
  }
}

void ResultStore::add_truth(std::span<const TurnaroundTruth> truth) {
  for (const TurnaroundTruth& t : truth) {
    if (t.gyro >= truth_.size()) continue;
    truth_[t.gyro].add(t);
    for (auto& per_gyro : results_) {
      if (per_gyro[t.gyro]->truth) per_gyro[t.gyro]->truth->add_truth(std::span(&t, 1));
    }
  }
}

void ResultStore::finish() {
  for (auto& per_gyro : results_) {
    for (auto& r : per_gyro) {
      if (r->truth) r->truth->finish();
    }
  }
}

std::size_t ResultStore::allan_resident_bytes() const {
  std::size_t bytes = 0;
  for (const auto& per_gyro : results_) {
    for (const auto& r : per_gyro) bytes += r->allan_uncompensated.resident_bytes() + r->allan_compensated.resident_bytes();
  }
  return bytes;
}

}  // namespace rlgc::session::detail
