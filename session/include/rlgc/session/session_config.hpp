// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Everything a session is opened from, as typed values: which source, the gyros' profiles
// and the overrides a front end's flags make, the compensators to run on the stream, the
// recording, and how much history the live figures keep. Front ends fill it; the engine
// checks it and says which setting is wrong (SessionError with the setting's name).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rlgc/calib/gyro_profile.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/defaults.hpp"
#include "rlgc/daq/virtual/virtual_card_config.hpp"

namespace rlgc::session {

struct UsbOptions {
  std::uint16_t vendor_id = defaults::kUsbVendorId;
  std::uint16_t product_id = defaults::kUsbProductId;
  double wait_s = 0.0;       ///< wait this long for a card to be plugged in
  double reconnect_s = 10.0; ///< after an unplug, wait this long for it to come back (0: end)
};

enum class Pacing {
  automatic,  ///< the virtual gyro in real time, files as fast as they read, cards as they send
  paced,      ///< to the wall clock at `speed`
  max,        ///< as fast as possible
};

struct SourceConfig {
  std::string spec = "auto";       ///< see parse_source_spec
  sim::VirtualCardConfig simulator;  ///< sim: the virtual card and its gyros (its duration is the session's)
  UsbOptions usb;
  std::string ptu_map;             ///< PTU files: inputs to gyro signals ("1:A+,2:A-,3:B+,4:B-"); sigrok: channels ("XA:A,XB:B")
  double samplerate_hz = 0.0;      ///< sigrok devices: the sample rate (0: the device's current)
  Pacing pacing = Pacing::automatic;
  double speed = 1.0;              ///< paced: card seconds per wall second
};

enum class FsyncMode { never, chunk, close };

struct RecordingConfig {
  bool enabled = false;
  /// "" with enabled: "<prefix>-<source>-<UTC time>.rlg" in the current directory.
  std::string path;
  std::string default_prefix = "rlgc";
  FsyncMode fsync = FsyncMode::close;
  double rotate_mb = 0.0;  ///< start a new part after this many MB (0: never)
  double rotate_s = 0.0;   ///< or this much card time (0: never)
};

/// One compensator on the stream. Its estimator settings are laid over each gyro's
/// effective ones; several compensators see the very same events (the paper study).
struct CompensatorSpec {
  std::string name = "main";
  calib::EstimatorSection estimator;
  /// > 0: observers see every window this compensator fits, with this many crossings per
  /// side at least (calibration caches them).
  int capture_crossings = 0;
  /// Where this compensator's dither-free angle comes from (nullopt: the session's).
  std::optional<AngleSource> angle_source = std::nullopt;
};

struct SessionConfig {
  SourceConfig source;
  /// Card time to run (s); 0: until the source ends or the session is stopped.
  double duration_s = 0.0;

  /// Profile files to use, each matched to a gyro of the source by serial (or by its
  /// [readout] card and group); one that matches no gyro is an error.
  std::vector<std::string> profile_paths;
  /// A directory of profiles: each gyro takes the newest one with its serial, if any.
  std::string profile_dir;
  /// What the front end's flags say about every gyro: wins over profiles, recordings and
  /// the defaults (its serial is ignored).
  calib::GyroProfile overrides;
  /// Bench latitude for the alignment figures; nullopt: the recording's or the virtual
  /// gyro's, else the default.
  std::optional<double> latitude_deg;
  double accuracy_mil = defaults::kAlignmentAccuracy_mil;

  std::vector<CompensatorSpec> compensators{CompensatorSpec{}};
  /// The dither-free angle: a gyro's pick-off if it has one wired, else its edges
  /// (automatic), or one of them for every gyro (pickoff: a gyro without one is an error).
  AngleSource angle_source = AngleSource::automatic;
  /// The pick-off angle's crossing times fitted over this many same-direction periods on
  /// each side, smoothing the card tick's rounding (0: the stamped times; pickoff_smoother.hpp).
  int pickoff_fit_periods = PickoffSmoothing{}.half_width_periods;
  /// Threads each compensator runs a card's gyros on (at most one per gyro; the results are
  /// the same with any number). 0: one per core where a gyro's angle is from the edges, else
  /// one (session.cpp, default_threads: the measurements).
  unsigned compensator_threads = 0;
  /// A file source's edge fits are taken from the cache an earlier replay left beside the
  /// file (`FILE.edge-fits/`), where it matches, and this replay's are left there for the
  /// next: the same results, ≈ 10× less compensator time (docs/compensator.md, "The edge-fit
  /// cache"). false: every window fitted, nothing written.
  bool edge_fit_cache = true;
  RecordingConfig recording;

  /// The span of card time a front end's live plots keep (0: the whole session). The
  /// session's own figures — live ARW and summary — always cover the whole session.
  double history_s = 0.0;
  /// false: no results are kept and the summary has counts only (export, import).
  bool summarize = true;
  /// Wall time between snapshots to the observers (s).
  double snapshot_interval_s = 0.25;
  /// The snapshots' ARW so far is recomputed this often (s); 0: snapshots carry none.
  double arw_refresh_s = 2.0;
};

}  // namespace rlgc::session
