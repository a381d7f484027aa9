#include "source_spec.hpp"

#include <charconv>
#include <cstdint>

#include <fmt/format.h>

#include "cli_error.hpp"

namespace rlgc::cli {

SourceSpec parse_source_spec(const std::string& text) {
  SourceSpec s;
  if (text == "auto") return s;
  if (text == "sim") {
    s.kind = SourceSpec::Kind::sim;
    return s;
  }
  if (text == "usb" || text.rfind("usb:", 0) == 0) {
    s.kind = SourceSpec::Kind::usb;
    if (text.size() > 4) s.serial = text.substr(4);
    if (text.size() == 4) throw UsageError("--source usb: needs a serial after the colon (or plain usb for any card)");
    return s;
  }
  if (text.rfind("replay:", 0) == 0 && text.size() > 7) {
    s.kind = SourceSpec::Kind::replay;
    s.file = text.substr(7);
    return s;
  }
  throw UsageError(fmt::format("--source must be auto, sim, usb[:SERIAL] or replay:FILE (got '{}')", text));
}

void parse_usb_id(const std::string& text, const std::string& flag, std::uint16_t& vid, std::uint16_t& pid) {
  const auto colon = text.find(':');
  auto hex = [&](std::string_view part, std::uint16_t& out) {
    if (part.rfind("0x", 0) == 0) part.remove_prefix(2);
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), out, 16);
    return ec == std::errc{} && end == part.data() + part.size() && !part.empty();
  };
  if (colon == std::string::npos || !hex(std::string_view(text).substr(0, colon), vid) ||
      !hex(std::string_view(text).substr(colon + 1), pid)) {
    throw UsageError(fmt::format("{} must be VID:PID in hex, e.g. 1209:4c47 (got '{}')", flag, text));
  }
}

}  // namespace rlgc::cli
