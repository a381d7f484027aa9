// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// How a session reports to whoever subscribes (libsigrok's datafeed: the source only
// produces blocks, the session routes them on). Every callback runs on the session's thread,
// in subscription order, and must return quickly: an observer that shows things on another
// thread (the GUI) copies what it needs and returns. SessionStart, SessionSnapshot and
// SessionSummary are plain values, safe to hand to another thread.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rlgc/calib/gyro_profile.hpp"
#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/event_block.hpp"
#include "rlgc/session/session_summary.hpp"

namespace rlgc::session {

/// A gyro as the session runs it.
struct ResolvedGyro {
  std::string serial;  ///< the gyro's serial (its profile's; else the source's name for it)
  std::string slot;    ///< the source's name for the channel group ("SIM-0", "SN1234/g0", …)
  /// Effective profile: flags over profile over recording over defaults, every value filled.
  calib::GyroProfile profile;
  std::string profile_source;       ///< the profile file applied ("" none)
  std::string profile_source_hash;  ///< its hash ("" none)
  double latitude_deg = 0.0;
  /// One per compensator of the session.
  std::vector<GyroCompensatorConfig> compensators;
};

struct SessionStart {
  std::string source_kind;
  std::string source_identity;
  std::string description;  ///< for a person: "virtual gyro (1 × 0.28 m triangle, 100 MHz card, paced …)"
  bool live = true;          ///< false: a file (replay, PTU)
  double clock_hz = 0.0;
  ChannelMap channels;       ///< which event channel is which gyro's A, B, pick-off
  double expected_duration_s = 0.0;  ///< card time the session should last (0: unknown)
  std::vector<ResolvedGyro> gyros;
  std::vector<std::string> compensators;  ///< names, in order
  std::vector<std::string> notes;         ///< set-up choices and overrides, once each
  std::string recording_path;             ///< "" not recording
};

struct GyroSnapshot {
  std::string serial;
  std::uint64_t events = 0;
  std::uint64_t turnarounds = 0;
  std::optional<double> angle_uncompensated_deg;  ///< turned since the first angle sample kept (nullopt: none yet)
  std::optional<double> angle_compensated_deg;
  std::optional<double> arw_uncompensated_deg_rth;  ///< nullopt until enough data
  std::optional<double> arw_compensated_deg_rth;
  std::optional<double> lockin_deg_per_s;  ///< learned by the first compensator's model
  std::optional<double> beta_rad;
  bool learning = false;
  /// The model's health at the latest turnaround (not_used for the other estimators).
  ModelHealth model_health = ModelHealth::not_used;
};

struct SessionSnapshot {
  double card_s = 0.0;
  double wall_s = 0.0;
  double duration_s = 0.0;   ///< expected (0: unknown)
  std::uint64_t events = 0;
  double events_per_s = 0.0; ///< since the previous snapshot
  std::uint64_t gaps = 0;
  std::uint64_t dropped = 0;  ///< events the recorder could not keep up with
  std::size_t max_queue_events = 0;
  std::string recording;
  std::vector<GyroSnapshot> gyros;
};

class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  [[nodiscard]] virtual std::string_view name() const = 0;
  virtual void on_start(const SessionStart& /*start*/) {}
  /// Every block the source delivered, before it is compensated (raw events, gaps, truth).
  virtual void on_block(const EventBlock& /*block*/) {}
  /// What compensator `compensator` made of the block.
  virtual void on_results(std::size_t /*compensator*/, std::span<const TurnaroundRecord> /*turns*/,
                          std::span<const AngleSample> /*angles*/) {}
  /// A compensator whose spec asks for it (CompensatorSpec::capture_crossings) shows every
  /// turnaround window it fits, while it fits it (the spans are valid only during the call).
  virtual void on_window(std::size_t /*compensator*/, std::size_t /*gyro*/, const TurnaroundWindow& /*window*/,
                         std::uint32_t /*reversals*/, std::uint64_t /*segment*/) {}
  virtual void on_snapshot(const SessionSnapshot& /*snapshot*/) {}
  virtual void on_end(const SessionSummary& /*summary*/) {}
};

}  // namespace rlgc::session
