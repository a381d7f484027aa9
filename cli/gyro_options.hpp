#pragma once
// The flags that describe a virtual gyro and card, shared by every subcommand that runs one.
#include <string>

#include <CLI/CLI.hpp>

#include "rlgc/daq/virtual/virtual_card.hpp"

namespace rlgc::cli {

struct GyroOptions {
  sim::GyroParams gyro;
  sim::VirtualCardConfig card;
  std::string shape = "triangle";
  std::string channels = "quad";
  int gyro_count = 1;

  /// Fills card.gyros from the flags; returns the first problem, naming its flag.
  [[nodiscard]] std::string finish();
};

/// `duration_help` describes --duration (the simulated time, or a live session's length).
void add_gyro_options(CLI::App& app, GyroOptions& options, const char* duration_help = "simulated time (s)");

}  // namespace rlgc::cli
