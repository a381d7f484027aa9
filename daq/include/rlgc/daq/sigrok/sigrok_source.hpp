// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A logic analyzer as a counter card, through libsigrok itself: a live device
// (`sigrok:DRIVER[:KEY=VALUE…]`, e.g. fx2lafw, demo) or a sigrok session file (.sr, v1 or
// v2, chunked or not, any unitsize) share one path, as in PulseView's devices/: libsigrok
// delivers logic packets, the edge extractor turns every level change of a mapped channel
// into an edge event (tick = sample index, clock = samplerate).
//
// Continuity: every sample libsigrok delivers is counted. A file that holds more samples
// than libsigrok could read (a missing or damaged chunk) ends in a marked gap and a note; a
// live device whose data the session could not take in time loses whole blocks as marked
// gaps (never a silent jump in time), and one that stops before its sample limit is an error
// naming how far it got (unplugged, firmware stopped).
//
// libsigrok and glibmm stay behind this header: nothing above daq/ sees them.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "rlgc/core/event_source.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"

namespace rlgc::sigrok {

struct SigrokLiveOptions {
  std::string driver;  ///< e.g. "fx2lafw", "demo"
  /// KEY=VALUE: the driver's scan options (conn=…) and device settings (pattern=…,
  /// logic_channels=…), as sigrok-cli takes them.
  std::vector<std::pair<std::string, std::string>> settings;
  double samplerate_hz = 0.0;  ///< 0: the device's current one
  double duration_s = 0.0;     ///< > 0: the device stops after this much (its sample limit)
};

struct SigrokSourceOptions {
  std::string file;  ///< a session file; empty: the live device below
  SigrokLiveOptions live;
  std::string map;   ///< see logic_map.hpp; empty: self-naming channels
  /// Blocks waiting for the session; a live device that outruns it loses blocks beyond this.
  std::size_t max_queued_blocks = 256;
};

/// "DRIVER[:KEY=VALUE…]" (what follows "sigrok:") -> live options; throws SigrokError.
SigrokLiveOptions parse_sigrok_device(const std::string& text);

/// What a session file holds, read without libsigrok (the zip's directory and metadata):
/// throws SigrokError naming what is wrong (not a zip, no metadata, a bad samplerate, …).
struct SrFileContents {
  SrMetadata metadata;
  int version = 0;             ///< the zip's `version` member (1 or 2)
  std::uint64_t samples = 0;   ///< in the logic chunks, by their sizes
  std::vector<std::string> chunks;
  std::string missing_chunk;   ///< the first gap in a v2 chunk sequence ("" none)
  std::uint64_t samples_after_missing = 0;  ///< in the chunks beyond it, which libsigrok never reads
};
SrFileContents inspect_sr_file(const std::string& path);

/// The logic analyzers libsigrok finds (USB drivers that need no connection string) and
/// the demo device.
struct SigrokDeviceListing {
  std::string spec;  ///< what --source takes: "sigrok:fx2lafw"
  std::string description;
  std::vector<std::string> channels;
};
std::vector<SigrokDeviceListing> list_sigrok_devices();

class SigrokSource final : public EventSource {
 public:
  /// Opens the file or the device and starts acquiring. Throws SigrokError.
  explicit SigrokSource(const SigrokSourceOptions& options);
  ~SigrokSource() override;
  SigrokSource(const SigrokSource&) = delete;
  SigrokSource& operator=(const SigrokSource&) = delete;

  [[nodiscard]] const SourceInfo& info() const override;
  bool read(EventBlock& block) override;
  bool request_stop() override;

  [[nodiscard]] bool live() const;
  [[nodiscard]] double samplerate_hz() const;
  [[nodiscard]] const std::string& map_text() const;
  [[nodiscard]] std::string description() const;
  /// Samples libsigrok delivered so far, and those lost (queue overflow, unreadable chunks).
  [[nodiscard]] std::uint64_t samples() const;
  [[nodiscard]] std::uint64_t lost_samples() const;
  /// What the user should know once the source ended (a short file, lost blocks).
  [[nodiscard]] std::vector<std::string> notes() const;
  /// The file's metadata (a session file only).
  [[nodiscard]] const SrMetadata& metadata() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rlgc::sigrok
