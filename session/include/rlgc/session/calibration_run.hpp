// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// rlgc calibrate as a session engine task: each recording is decoded once through a session
// whose compensator shows every turnaround window (the capture), then calib/ sweeps, chooses
// and identifies per gyro, and the profiles and reports are written (docs/calibration.md).
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/calib/calibration.hpp"
#include "rlgc/session/session_config.hpp"

namespace rlgc::session {

struct CalibrateConfig {
  std::vector<std::string> recordings;  ///< .rlg recordings or PTU files
  /// Profiles, flags (overrides), the PTU map: as for a replay. Its source is each recording.
  SessionConfig base;
  std::string gyro = "all";  ///< a gyro's serial, or all
  calib::Grid grid;
  double train_fraction = 0.6;
  unsigned jobs = 1;
  std::string output_dir = ".";
  std::string date_utc;  ///< "YYYY-MM-DDTHH:MM:SSZ" stamped into profiles and reports
};

/// What one recording gave.
struct RecordingUse {
  std::string file;
  double data_s = 0.0;  ///< card time with turnarounds
  std::uint64_t chunks_bad = 0;
  std::vector<std::string> problems;
  std::string end_reason;
};

struct GyroCalibration {
  std::string serial;
  calib::GyroProfile base;        ///< the effective profile before (flags, profile, recording, defaults)
  calib::CalibrationReport report;
  std::string profile_path;       ///< written ("" none: stopped, or nothing could be chosen)
  bool simulated = false;         ///< the truth figures in the report are the simulator's
};

struct CalibrationOutcome {
  std::vector<RecordingUse> recordings;
  std::vector<GyroCalibration> gyros;
  std::vector<std::string> notes;
  std::string json_path;
  std::string csv_path;
  std::string markdown_path;
  bool complete = false;
};

/// (what, done, total): "decoding FILE" in card seconds, "sweeping SERIAL" in settings.
using CalibrationStatus = std::function<void(const std::string&, double, double)>;

/// Throws SessionError: a recording that cannot be read (config), an unknown gyro, a bad
/// grid, too little data (config, saying how much is needed); io if a file cannot be written.
/// A stop request ends it early: the reports hold the rows so far, no profile is written.
CalibrationOutcome run_calibration(const CalibrateConfig& config, const CalibrationStatus& status = {},
                                   std::stop_token stop = {});

struct CheckOutcome {
  std::string serial;
  calib::CheckResult result;
};

/// rlgc calibrate --check: does the gyro of `profile_path` in `recording` still match it?
CheckOutcome check_recording(const std::string& profile_path, const std::string& recording, SessionConfig base);

/// The reports' text, as written (for the GUI's view and for tests).
nlohmann::json calibration_json(const CalibrateConfig& config, const CalibrationOutcome& outcome);
std::string calibration_csv(const CalibrationOutcome& outcome);
std::string calibration_markdown(const CalibrateConfig& config, const CalibrationOutcome& outcome);

}  // namespace rlgc::session
