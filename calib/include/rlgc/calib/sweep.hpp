// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The calibration's building blocks, pure functions over a GyroCapture: refit every
// turnaround with one window, replay what a compensator with one setting would have applied,
// score it by the Allan ARW of the compensated dither-free angle, choose by the one-standard-
// error rule, and identify Ω_L, β and the dither from the same fits.
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rlgc/calib/gyro_profile.hpp"
#include "rlgc/calib/turnaround_cache.hpp"
#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/analysis/session_summary.hpp"

namespace rlgc::calib {

/// The averaging times the ARW is fitted over (s): the −½ slope from 0.1 to 10 s.
inline constexpr double kArwTauMin_s = 0.1;
inline constexpr double kArwTauMax_s = 10.0;

/// One setting of the sweep.
struct Candidate {
  EstimatorKind kind = EstimatorKind::model;
  int skip = EstimatorSettings{}.skip;
  int fit = EstimatorSettings{}.fit;
  double forgetting = 0.9995;
  int warmup = 200;
  int paper_points = 4;
  bool paper_zero_crossings_only = true;
  // Not swept: carried from the gyro's settings so a refit applies what a session would.
  int harmonics = EstimatorSettings{}.harmonics;
  bool adaptive_memory = EstimatorSettings{}.adaptive_memory;
  bool consistency_check = EstimatorSettings{}.consistency_check;

  [[nodiscard]] std::string label() const;
  /// The estimator settings this candidate stands for.
  [[nodiscard]] EstimatorSettings settings() const;
  /// The memory of the model in turnarounds (1/(1−λ)); 0 for the others.
  [[nodiscard]] double memory_turnarounds() const;
  friend bool operator==(const Candidate&, const Candidate&) = default;
};

/// Every turnaround of a capture refitted with one window (or with the paper's fit).
struct WindowFits {
  EstimatorKind fit_kind = EstimatorKind::joint;  ///< joint (joint and model share it) or paper
  int skip = 0;
  int fit = 0;
  std::vector<StepFit> fits;  ///< one per turnaround of the capture
};

WindowFits fit_window(const GyroCapture& capture, const Candidate& candidate);
/// The same into `out`, reusing its storage (a sweep refits hundreds of times: fresh
/// buffers of this size cost page faults, and their release stalls the other threads).
void fit_window(const GyroCapture& capture, const Candidate& candidate, WindowFits& out);

/// Several windows at once: `out[k]` for `windows[k]`, each sized to the capture's
/// turnarounds, of which this call fits [begin, end) (a sweep splits them between threads).
/// Each turnaround's joint-fit terms are computed once for every window that shares them;
/// paper candidates are fitted alone. The fits are those of fit_window, bit for bit.
void start_fits(const GyroCapture& capture, const Candidate& candidate, WindowFits& out);
void fit_windows(const GyroCapture& capture, std::span<const Candidate> windows, std::span<WindowFits* const> out,
                 std::size_t begin, std::size_t end);

struct Score {
  bool ok = false;
  std::string why_not;
  ArwFit arw;  ///< compensated (uncompensated for the baseline), rad/√s, over 0.1–10 s
  std::size_t turnarounds = 0;
  std::size_t failed_fits = 0;
  std::size_t angle_samples = 0;
  double data_s = 0.0;  ///< card time scored (after the model's learning phase)
  double learning_s = 0.0;
  std::optional<LockinPrior> learned;  ///< the model's constants at the end of the range
  std::optional<TruthComparison> truth;
};

/// What a compensator with `candidate` would have applied to the turnarounds in `range`,
/// and the ARW of the resulting dither-free angle. `warm`: the model starts from these
/// constants (a held-out part) instead of learning from scratch. `scored_from_s`: the
/// compensator runs over all of `range`, the ARW and the truth are read from here on (a
/// young model's first memory left out of a score that is meant to show its steady state).
Score evaluate(const GyroCapture& capture, const WindowFits& fits, const Candidate& candidate, TimeRange range,
               const std::optional<LockinPrior>& warm = std::nullopt,
               double scored_from_s = -std::numeric_limits<double>::infinity());
/// The uncompensated angle's ARW over `range` (the same for every candidate).
Score evaluate_uncompensated(const GyroCapture& capture, TimeRange range);

/// Combines the scores of several recordings (their ARW² weighted by EDF).
Score combine(std::span<const Score> scores);

/// The simplest candidate whose ARW is within one standard error of the best one's.
/// Simpler: a smaller window (skip + fit), then joint before model, fewer fitted crossings,
/// fewer skipped, a forgetting factor nearer `preferred`'s. Only resolved ARWs count
/// (arw_resolved), where any is. A candidate whose ARW is below the record's resolution with
/// a 95 % upper bound under the best resolved ARW wins over every resolved one (`preferred`
/// among such, else the lowest bound).
std::size_t select_one_standard_error(std::span<const Candidate> candidates, std::span<const Score> scores,
                                      const Candidate& preferred);

struct LockinBlock {
  double t_mid_s = 0.0;
  double lockin_rad_per_s = 0.0;
  double beta_rad = 0.0;
};

struct LockinEstimate {
  bool ok = false;
  std::string why_not;
  double lockin_rad_per_s = 0.0;
  /// 1σ: the regression's, scaled up when the blocks scatter beyond it (a drifting Ω_L).
  double lockin_sigma_rad_per_s = 0.0;
  double beta_rad = 0.0;  ///< over the range, or at beta_at_s when it drifts (beta_turned)
  double beta_sigma_rad = 0.0;
  bool beta_turned = false;  ///< β drifted: Ω_L fitted with it turning, β given at beta_at_s
  double beta_at_s = 0.0;
  std::size_t turnarounds = 0;
  std::vector<LockinBlock> blocks;  ///< the same over consecutive stretches: the drift
  double lockin_drift_per_h = 0.0;  ///< relative change of Ω_L per hour (fit over the blocks)
  double lockin_drift_sigma_per_h = 0.0;
  double beta_drift_rad_per_h = 0.0;
  double beta_drift_sigma_rad_per_h = 0.0;
  [[nodiscard]] bool beta_drifts() const { return drift_is_significant(beta_drift_rad_per_h, beta_drift_sigma_rad_per_h); }
  [[nodiscard]] bool lockin_drifts() const { return drift_is_significant(lockin_drift_per_h, lockin_drift_sigma_per_h); }
};

/// Ω_L and β by least squares of the fitted steps on the first-order regressors
/// (methods.md §2) over `range`, with their uncertainties, and over `blocks` stretches.
/// When the blocks' β drifts significantly, Ω_L is refitted over the range with β turning at
/// that rate (a constant-β fit would read the mean of a turning vector, far short of Ω_L).
LockinEstimate identify_lockin(const GyroCapture& capture, const WindowFits& fits, TimeRange range,
                               std::size_t blocks = 10);

struct DitherEstimate {
  bool ok = false;
  double freq_hz = 0.0;            ///< from the turnaround times (two per cycle)
  double freq_sigma_hz = 0.0;
  double peak_rate_rad_per_s = 0.0;  ///< mean, from the fitted curvature a = 2πK·Ω_d·2πf_d
  double peak_rate_sigma_rad_per_s = 0.0;
  double peak_rate_spread_rel = 0.0;  ///< RMS turnaround-to-turnaround variation (the dither noise)
  std::size_t turnarounds = 0;
};

/// The dither as the edges show it, over `range`.
DitherEstimate measure_dither(const GyroCapture& capture, const WindowFits& fits, TimeRange range);

/// Card time needed for the Allan deviation at 1 s to rank windows: its relative standard
/// error at most `relative_error` at the capture's angle rate.
double minimum_data_s(double angle_rate_hz, double relative_error = 0.1);

}  // namespace rlgc::calib
