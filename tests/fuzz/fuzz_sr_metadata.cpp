// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target: any bytes as a sigrok session file's metadata, then a channel map over
// whatever channels it names. Every failure must be a SigrokError sentence, never a crash.
#include <cstdint>
#include <string_view>

#include "rlgc/daq/sigrok/logic_map.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const rlgc::sigrok::SrMetadata m = rlgc::sigrok::parse_sr_metadata(text, "fuzz.sr");
    (void)rlgc::sigrok::parse_logic_map("", m.channels, "fuzz.sr");
  } catch (const rlgc::sigrok::SigrokError&) {
  }
  try {
    (void)rlgc::sigrok::parse_samplerate(text);
  } catch (const rlgc::sigrok::SigrokError&) {
  }
  return 0;
}
