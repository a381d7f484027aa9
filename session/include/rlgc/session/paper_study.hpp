// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The seed paper's numerical study, reproduced on the virtual gyro: 15, 28 and 34 cm
// triangles × 20 and 100 MHz cards × every estimator on the very same events (one session
// per case, three compensators on its stream); truth- and Allan-based random walk, Fig. 9
// (estimated vs true step), Figs. 10–11 (integrated error), the alignment-time reduction,
// against the paper's claim (RW 1/2–1/3, time 1/4–1/9).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/defaults.hpp"

namespace rlgc::session {

struct PaperStudyOptions {
  double duration_s = 100.0;  ///< simulated per length and clock
  std::uint64_t seed = 1;
  double accuracy_mil = defaults::kAlignmentAccuracy_mil;
  double latitude_deg = defaults::kLatitude_deg;
  unsigned jobs = 2;  ///< cases run side by side
  /// The paper's grid of lengths and clocks (its gyro), and the cases beyond it: a 28 cm
  /// gyro with lock-in harmonics, warming up, drifting, with an off-nominal or distorted
  /// dither, on a 100 and a 20 MHz card, and on a picosecond time tagger.
  bool paper_cases = true;
  bool real_gyro_cases = true;
};

struct PaperRow {
  std::string gyro_case = "nominal";  ///< "nominal" (the paper's gyro) or a real-gyro case
  double length_m = 0.0;
  double clock_hz = 0.0;
  EstimatorKind kind = EstimatorKind::model;
  /// pickoff for every estimator; edges for the model run again on the 28 cm cases with the
  /// angle from the edges (the angle without a pick-off, against the pick-off's).
  AngleSource angle_source = AngleSource::pickoff;
  double rw_unc_deg_rth = 0.0;   ///< from the truth
  double rw_comp_deg_rth = 0.0;
  double ratio = 0.0;
  /// From the Allan deviation; none where its curve gave no white-rate (τ^-½) term (white
  /// angle noise covers a short run's curve when the walk is small).
  std::optional<double> arw_unc_deg_rth;
  std::optional<double> arw_comp_deg_rth;
  double step_corr = 0.0;
  double step_slope = 0.0;
  /// The simulator's own: first-order theory's RMS residual against the true steps, relative
  /// (none where the source kept no truth summary).
  std::optional<double> fresnel_rms_rel;
  double align_unc_s = 0.0;      ///< eq. 2 from the truth-based random walk
  double align_comp_s = 0.0;
  std::optional<double> lockin_deg_per_s;  ///< learned (not by the paper estimator)
  std::optional<double> beta_rad;
  /// model only: share of settled turnarounds where it disagreed with the fits.
  std::optional<double> model_disagreed;
};

struct PaperStudy {
  PaperStudyOptions options;
  double wall_s = 0.0;
  std::vector<PaperRow> rows;
  nlohmann::json fig9_28cm_100mhz;     ///< per estimator: time, true and estimated step
  nlohmann::json fig10_11_28cm_100mhz; ///< per estimator: integrated error without/with correction

  [[nodiscard]] nlohmann::json to_json() const;
  /// docs/results.md: the table and the comparison with the paper's claim.
  [[nodiscard]] std::string to_markdown() const;
};

/// "100 MHz", "20 MHz", "1 ps" (a time tagger): how a report names a clock.
std::string clock_label(double clock_hz);

/// `progress(done, total, case_label, case_wall_s)` after each case (any thread, one at a time).
using PaperProgress = std::function<void(std::size_t, std::size_t, const std::string&, double)>;
PaperStudy run_paper_study(const PaperStudyOptions& options, const PaperProgress& progress = {});

}  // namespace rlgc::session
