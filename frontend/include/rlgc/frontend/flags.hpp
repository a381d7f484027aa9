// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The flags of the session commands, in groups, and how each group fills a SessionConfig:
// one set for every front end (rlgc, rlgc-gui), so a flag means the same in each.
// A flag the user did not give leaves the config's value alone, so that a gyro's profile
// or its recording decides (precedence: flag > profile > recording > default).
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rlgc/daq/virtual/virtual_card_config.hpp"
#include "rlgc/session/session_config.hpp"
#include "rlgc/session/source_spec.hpp"

namespace rlgc::frontend {

/// What a gyro is: --length, --shape, --dither-freq (for any source; for the virtual gyro
/// also its physics) and the bench's --latitude.
struct GyroFlags {
  double length_m = defaults::kPerimeter_m;
  std::string shape = "triangle";
  double dither_freq_hz = defaults::kDitherFreq_hz;
  double latitude_deg = defaults::kLatitude_deg;
  std::vector<CLI::Option*> given_;  // length, shape, dither-freq, latitude

  void add(CLI::App& app);
  /// Sets the overrides and latitude the user gave; throws UsageError naming the flag.
  void apply(session::SessionConfig& c) const;
};

/// The virtual gyro and card: its physics, detector, clock, seed, number of gyros.
struct SimFlags {
  sim::GyroParams gyro;
  sim::VirtualCardConfig card;
  std::string channels = "quad";
  int gyro_count = 1;
  std::vector<std::string> harmonics;  ///< "n:h:phase" per lock-in harmonic
  std::vector<CLI::Option*> physics_;  // the flags that describe only the virtual gyro

  void add(CLI::App& app);
  /// Fills c.source.simulator (with the geometry and latitude of `g`); throws UsageError.
  void apply(session::SessionConfig& c, const GyroFlags& g) const;
  /// The first physics flag given, or "" (they mean nothing for a card or a file).
  [[nodiscard]] std::string first_given() const;
};

struct EstimatorFlags {
  std::string name = "model";
  EstimatorSettings settings;
  double accuracy_mil = defaults::kAlignmentAccuracy_mil;
  std::string angle_from = "auto";
  int pickoff_fit_periods = PickoffSmoothing{}.half_width_periods;
  unsigned threads = 0;
  bool edge_fit_cache = true;
  std::vector<CLI::Option*> given_;

  void add(CLI::App& app);
  void apply(session::SessionConfig& c) const;
};

struct ProfileFlags {
  std::vector<std::string> paths;
  std::string dir;

  void add(CLI::App& app);
  void apply(session::SessionConfig& c) const;
};

struct UsbFlags {
  std::string usb_id = session::usb_id_string(defaults::kUsbVendorId, defaults::kUsbProductId);
  double wait_s = 0.0;
  double reconnect_s = 10.0;

  void add(CLI::App& app);
  void apply(session::SessionConfig& c) const;
};

/// --map for PTU files.
/// Which input or logic channel carries which gyro signal (PTU files, sigrok), and a
/// logic analyzer's sample rate.
struct MapFlags {
  std::string map;
  std::string samplerate;
  void add(CLI::App& app);
  void apply(session::SessionConfig& c) const;
};

struct RecordingFlags {
  std::string output;
  std::string fsync = "close";
  double rotate_mb = 0.0;
  double rotate_s = 0.0;

  /// --fsync, --rotate-mb, --rotate-s (--output is each command's own).
  void add(CLI::App& app);
  void apply(session::SessionConfig& c) const;
};

/// "max" → max; "realtime" → 1; a factor > 0. Throws UsageError naming `flag`.
void parse_speed(const std::string& text, const std::string& flag, session::SourceConfig& source);

}  // namespace rlgc::frontend
