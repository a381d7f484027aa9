// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The `metadata` member of a sigrok session file (.sr, a zip): an INI text naming the
// capture's samplerate, sample width and channels. libsigrok reads the data; rlgc reads the
// metadata itself first, so that every way a file can be wrong is one sentence that names
// the problem (libsigrok only says "file format error"), and so it can be fuzzed alone.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rlgc::sigrok {

struct SigrokError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct SrChannel {
  unsigned index = 0;  ///< bit in a sample (probeN is bit N-1)
  std::string name;
};

struct SrMetadata {
  std::string sigrok_version;  ///< [global] "sigrok version", "" when absent
  std::string capturefile;     ///< "logic-1": the data is logic-1 (v1) or logic-1-1, logic-1-2, … (v2)
  double samplerate_hz = 0.0;
  unsigned unitsize = 1;       ///< bytes per sample
  unsigned total_probes = 0;
  std::vector<SrChannel> channels;  ///< the named logic channels, by index
};

/// "1 MHz", "1MHz", "12.500000 MHz", "24000000", "250 kHz", "1 GHz" -> Hz; throws
/// SigrokError naming the text.
double parse_samplerate(std::string_view text);

/// Parses the metadata of `file` (for messages). Throws SigrokError: no device section, no
/// capture file, samplerate missing or unreadable, unitsize missing or outside 1-8 bytes,
/// unitsize too small or larger than the channels need, a channel outside the total.
SrMetadata parse_sr_metadata(std::string_view text, const std::string& file);

}  // namespace rlgc::sigrok
