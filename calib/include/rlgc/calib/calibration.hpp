// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibration of one gyro from its captures (docs/calibration.md): sweep the estimator and
// its window over the grid, score each on training data by the Allan ARW of the compensated
// angle, choose by the one-standard-error rule, then the model's forgetting factor on that
// window; test the choice on held-out data with the model started from the trained Ω_L, β;
// identify Ω_L, β and the dither. Pure: no files, no terminal (session/ runs it).
#include <atomic>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rlgc/calib/gyro_profile.hpp"
#include "rlgc/calib/sweep.hpp"

namespace rlgc::calib {

/// What is swept. Text form: "skip=0-4,fit=5-24,estimator=joint+model,forgetting=0.999+0.9995"
/// (any subset of the keys; the others keep their defaults).
struct Grid {
  std::vector<EstimatorKind> kinds{EstimatorKind::joint, EstimatorKind::model};
  std::vector<int> skips{0, 1, 2, 3, 4};
  std::vector<int> fits{5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 18, 20, 22, 24};
  std::vector<double> forgettings{0.999, 0.9995, 0.9998, 0.9999};

  /// Throws std::invalid_argument naming the key and what is wrong.
  static Grid parse(std::string_view text);
  /// Empty if the grid can be swept, else why not.
  [[nodiscard]] std::string validate() const;
  [[nodiscard]] std::string describe() const;
  [[nodiscard]] int max_window() const;
};

struct CalibrationOptions {
  Grid grid;
  double train_fraction = 0.6;
  unsigned jobs = 1;
  /// The gyro's current settings (its profile, or the defaults): scored beside, and the
  /// forgetting factor and warm-up the window sweep uses.
  Candidate baseline;
};

struct ConfigResult {
  Candidate candidate;
  Score train;
  Score test;
  bool test_worse = false;  ///< test ARW above train by more than two standard errors
};

/// With several recordings, each is held out once (its settings chosen on the others).
struct Fold {
  std::string held_out;
  std::size_t chosen = 0;  ///< into CalibrationReport::rows
  Score test;
};

struct CalibrationReport {
  std::string serial;
  std::vector<std::string> recordings;
  std::string method;
  double train_s = 0.0;
  double test_s = 0.0;
  double gap_s = 0.0;
  std::vector<ConfigResult> rows;  ///< the window sweep in grid order, then the forgetting sweep
  std::size_t windows_done = 0;
  std::size_t windows_total = 0;
  std::optional<std::size_t> chosen;  ///< into rows
  ConfigResult baseline;
  Score uncompensated_train;
  Score uncompensated_test;
  std::vector<Fold> folds;
  LockinEstimate lockin;
  DitherEstimate dither;
  std::vector<std::string> flags;  ///< what deserves a look
  bool complete = false;           ///< false: stopped, the rows so far only
};

/// (done, total) steps of the sweep, after each window.
using CalibrationProgress = std::function<void(std::size_t, std::size_t)>;

/// Throws std::invalid_argument: a bad grid, no dither-free angle, too little data (saying
/// how much is needed). `stop` (may be null) ends the sweep early: the report then has the
/// rows so far, complete = false, and no choice.
CalibrationReport calibrate(std::span<const GyroCapture* const> recordings, const CalibrationOptions& options,
                            const CalibrationProgress& progress = {}, const std::atomic<bool>* stop = nullptr);

/// `base` with the chosen estimator, the identified lock-in, the measured dither (quality)
/// and how it was calibrated. Precondition: report.chosen.
GyroProfile calibrated_profile(const GyroProfile& base, const CalibrationReport& report, const std::string& date_utc,
                               const std::string& software);

/// The candidate a profile's estimator settings make.
Candidate candidate_of(const GyroProfile& profile);

struct CheckItem {
  std::string name;
  bool pass = false;
  std::string detail;
  bool compared = true;  ///< false: shown for the record, not a test (pass is then true)
};

struct CheckResult {
  bool pass = false;
  std::vector<CheckItem> items;
  Score score;
  LockinEstimate lockin;
};

/// Does the gyro of `capture` still match `profile`? Its ARW with the profile's settings
/// (the model started from the profile's Ω_L, β) against the profile's held-out interval,
/// and Ω_L and β within their combined 3σ.
CheckResult check_profile(const GyroProfile& profile, const GyroCapture& capture);

}  // namespace rlgc::calib
