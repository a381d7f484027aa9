// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The one place sources are opened, for every front end (PulseView's devices/: a card, a
// recording and an input file share one path): auto | sim | usb[:SERIAL] | replay:FILE |
// FILE (.rlg or .ptu). Besides the source, it returns what the source says of its gyros,
// which the gyro set-up layers under profiles and flags.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyro_setup.hpp"
#include "rlgc/core/event_source.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"
#include "rlgc/session/session_config.hpp"

namespace rlgc {
class PacedSource;
class ReadAheadSource;
namespace usb {
class UsbCard;
}
namespace rec {
class ReplaySource;
class PtuSource;
}  // namespace rec
namespace sigrok {
class SigrokSource;
}
}  // namespace rlgc

namespace rlgc::session::detail {

struct OpenedSource {
  OpenedSource();
  ~OpenedSource();
  OpenedSource(OpenedSource&&) noexcept;
  OpenedSource& operator=(OpenedSource&&) noexcept;

  std::unique_ptr<EventSource> device;  ///< the card, the virtual card or the file
  std::unique_ptr<PacedSource> paced;   ///< wraps `device` when paced
  /// Wraps `device` when a whole file is read as fast as possible (declared after it, so
  /// it stops reading before the file closes).
  std::unique_ptr<ReadAheadSource> read_ahead;
  EventSource* read_from = nullptr;     ///< what the session reads
  usb::UsbCard* usb = nullptr;          ///< set for a USB card (its stats)
  rec::ReplaySource* replay = nullptr;  ///< set for a recording (its diagnostics)
  rec::PtuSource* ptu = nullptr;        ///< set for a PTU file
  sigrok::SigrokSource* sigrok = nullptr;  ///< set for a sigrok device or session file
  std::string kind;                     ///< "sim", "usb", "replay", "ptu", or the source's own
  std::string description;
  bool live = true;
  double expected_duration_s = 0.0;
  std::vector<std::string> notes;
  std::vector<GyroSlot> slots;          ///< per channel group
  std::string card_serial;              ///< for profiles that name their card
  /// Per gyro: the virtual gyro's physics, when known (truth figures).
  std::vector<std::optional<sim::GyroParams>> sim_params;
  double sim_duration_s = 0.0;
  // What a recording of this source carries besides the gyros.
  nlohmann::json source_details = nlohmann::json::object();
  nlohmann::json simulator;
  nlohmann::json ptu_header;
  std::string file_format;  ///< for a file: "rlgc recording", "PicoHarp T2", …
  std::string file_path;    ///< for a file: its path (the edge-fit cache sits beside it)
};

/// Throws SessionError: config (bad spec, unreadable file, bad map), source (no card,
/// access denied, card refuses).
OpenedSource open_source(const SessionConfig& config);

/// A source someone else opened: only its own info is known.
OpenedSource adopt_source(std::unique_ptr<EventSource> source, bool live);

}  // namespace rlgc::session::detail
