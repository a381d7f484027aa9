#pragma once
// --source for live sessions: auto | sim | usb[:SERIAL] | replay:FILE.
#include <string>

namespace rlgc::cli {

struct SourceSpec {
  enum class Kind { automatic, sim, usb, replay };
  Kind kind = Kind::automatic;
  std::string serial;  ///< usb: the card wanted ("" any)
  std::string file;    ///< replay: the recording
};

/// Throws UsageError naming --source.
SourceSpec parse_source_spec(const std::string& text);

/// "1209:4c47" (hex) -> ids; throws UsageError naming `flag`.
void parse_usb_id(const std::string& text, const std::string& flag, std::uint16_t& vid, std::uint16_t& pid);

}  // namespace rlgc::cli
