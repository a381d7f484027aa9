// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What a session keeps for its live figures and its summary: per compensator and gyro,
// running figures over the whole session — counts, latency, the learning phase, the first
// and last angle, a thinned angle series, the Allan sums of the dither-free angle both ways
// and the match with the simulator's truth — and per gyro the truth's own figures. Nothing
// here grows with the session: the Allan deviation's phase goes to spill files (8 bytes a
// sample, on disk, not in RAM), the rest is a fixed set of sums. An overnight run has the
// same summary as a batch computation over everything it saw.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rlgc/core/analysis/running_figures.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/truth.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/session/session_summary.hpp"

namespace rlgc::session::detail {

/// At most kAngleSeriesPoints of the angle for reports (half as many at least), every
/// 2^k-th sample.
class AngleSeries {
 public:
  static constexpr std::size_t kPoints = CompensationFigures::kAngleSeriesPoints;
  void add(const AngleSample& s);
  [[nodiscard]] const std::vector<AngleSample>& points() const { return points_; }

 private:
  std::vector<AngleSample> points_;
  std::size_t stride_ = 1;
  std::size_t seen_ = 0;
};

struct GyroResults {
  GyroResults(double k_fringes_per_rad, double dither_freq_hz, bool with_truth, const std::string& spill_dir,
              std::uint64_t settle_turnarounds = 0);

  std::uint64_t turns = 0;
  double latency_sum_s = 0.0;
  double latency_max_s = 0.0;
  double learning_end_s = 0.0;  ///< the last learning turnaround's time
  bool learning_now = false;    ///< the last turnaround was a learning one
  /// Turnarounds by the model's health (ModelHealth order) and the sum of its weights, once
  /// the model has settled (`settle_turnarounds` after learning).
  std::array<std::uint64_t, 5> health{};
  double model_weight_sum = 0.0;
  std::uint64_t settle_turnarounds = 0;
  std::uint64_t since_learning = 0;
  ModelHealth health_now = ModelHealth::not_used;
  std::uint64_t angles = 0;
  std::optional<AngleSample> first_angle;
  std::optional<AngleSample> last_angle;
  AngleSeries series;
  AngleAllan allan_uncompensated;
  AngleAllan allan_compensated;
  std::optional<TruthMatcher> truth;  ///< simulated sources only
};

class ResultStore {
 public:
  struct GyroSetup {
    double k_fringes_per_rad = 0.0;
    double dither_freq_hz = 0.0;
    bool with_truth = false;
    /// Turnarounds after its learning phase before the model has filled its longest memory:
    /// its health is tallied for the verdict only after them.
    std::uint64_t settle_turnarounds = 0;
  };
  /// `gyros[c][g]` describes gyro g of compensator c; the Allan spill files go in `spill_dir`.
  ResultStore(const std::vector<std::vector<GyroSetup>>& gyros, std::size_t gyro_count, const std::string& spill_dir);

  void add(std::size_t compensator, std::span<const TurnaroundRecord> turns, std::span<const AngleSample> angles);
  void add_truth(std::span<const TurnaroundTruth> truth);
  /// Matches the truth still waiting (the end of the session).
  void finish();

  [[nodiscard]] GyroResults& results(std::size_t compensator, std::size_t gyro) { return *results_[compensator][gyro]; }
  [[nodiscard]] const TruthSummaryAccumulator& truth(std::size_t gyro) const { return truth_[gyro]; }
  /// RAM the Allan phase stores hold (their buffers; the phase itself is on disk).
  [[nodiscard]] std::size_t allan_resident_bytes() const;

  /// Angle samples gathered before the Allan sums are brought up to date (~20 s at 800/s):
  /// an update then costs little per sample and reads its lags in long runs.
  static constexpr std::size_t kAllanUpdateEvery = 16384;
  /// What one update on the session's thread may catch up of an octave that joined late
  /// (~10 ms of work): the live view is never held up by a pass over hours of data; the
  /// summary takes no limit.
  static constexpr std::size_t kLiveCatchUp_samples = std::size_t{1} << 20;

 private:
  std::vector<std::vector<std::unique_ptr<GyroResults>>> results_;  // [compensator][gyro]
  std::vector<TruthSummaryAccumulator> truth_;
  std::vector<std::vector<TurnaroundRecord>> scratch_turns_;  // per gyro, reused
};

}  // namespace rlgc::session::detail
