// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The flags of a live bench session (`rlgc bench`, `rlgc-gui`): the source and its length,
// the gyro (profile, flags, the virtual gyro's physics), the estimator, the recording, the
// pacing and the history -- and the one SessionConfig they make, so that a front end given
// the same flags runs the very same session.
#include <string>

#include <CLI/CLI.hpp>

#include "rlgc/frontend/flags.hpp"

namespace rlgc::frontend {

struct BenchFlags {
  std::string source = "auto";
  GyroFlags gyro;
  SimFlags sim;
  EstimatorFlags estimator;
  ProfileFlags profiles;
  UsbFlags usb;
  MapFlags map;
  double duration_s = 0.0;
  std::string output;
  bool no_record = false;
  std::string pace = "auto";
  double history_s = 600.0;

  void add(CLI::App& app);
  /// Throws UsageError naming the flag.
  [[nodiscard]] session::SessionConfig to_config() const;
};

}  // namespace rlgc::frontend
