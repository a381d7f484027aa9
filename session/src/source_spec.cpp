// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/source_spec.hpp"

#include <array>
#include <charconv>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "rlgc/core/defaults.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"
#include "rlgc/replay/format.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

constexpr std::string_view kUsage =
    "source must be auto, sim, usb[:SERIAL], sigrok:DRIVER[:KEY=VALUE...] or replay:FILE (a .rlg recording, a .ptu "
    "or a sigrok .sr file)";

SessionError bad_spec(std::string_view text) {
  return SessionError(ErrorKind::config, fmt::format("{} (got '{}')", kUsage, text), "source");
}

}  // namespace

SourceSpec parse_source_spec(std::string_view text) {
  SourceSpec s;
  if (text == "auto") return s;
  if (text == "sim") {
    s.kind = SourceSpec::Kind::sim;
    return s;
  }
  if (text == "usb" || text.starts_with("usb:")) {
    if (text.size() == 4) {
      throw SessionError(ErrorKind::config, "source usb: needs a serial after the colon (or plain usb for any card)",
                         "source");
    }
    s.kind = SourceSpec::Kind::usb;
    if (text.size() > 4) s.serial = std::string(text.substr(4));
    return s;
  }
  if (text.starts_with("sigrok:")) {
    if (text.size() == 7) {
      throw SessionError(ErrorKind::config, "source sigrok: needs a driver after the colon, e.g. sigrok:fx2lafw or sigrok:demo",
                         "source");
    }
    s.kind = SourceSpec::Kind::sigrok;
    s.sigrok = std::string(text.substr(7));
    return s;
  }
  if (text.starts_with("replay:") && text.size() > 7) {
    s.kind = SourceSpec::Kind::file;
    s.file = std::string(text.substr(7));
    return s;
  }
  // A bare file name: a recording or a PTU file that exists.
  if (!text.empty() && detect_file_kind(std::string(text)) != FileKind::unknown) {
    s.kind = SourceSpec::Kind::file;
    s.file = std::string(text);
    return s;
  }
  throw bad_spec(text);
}

FileKind detect_file_kind(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> magic{};
  in.read(magic.data(), magic.size());
  if (!in) return FileKind::unknown;
  if (std::memcmp(magic.data(), "PQTTTR", 6) == 0) return FileKind::ptu;
  if (std::memcmp(magic.data(), "PK\x03\x04", 4) == 0) return FileKind::sigrok;  // a zip: the reader says if it is one
  if (std::memcmp(magic.data(), rec::kFileMagic.data(), rec::kFileMagic.size()) == 0) return FileKind::recording;
  return FileKind::unknown;
}

double parse_samplerate(std::string_view text) {
  try {
    return sigrok::parse_samplerate(text);
  } catch (const sigrok::SigrokError& e) {
    throw SessionError(ErrorKind::config, e.what(), "samplerate");
  }
}

std::string usb_id_string(std::uint16_t vendor_id, std::uint16_t product_id) {
  return fmt::format("{:04x}:{:04x}", vendor_id, product_id);
}

void parse_usb_id(std::string_view text, const std::string& field, std::uint16_t& vid, std::uint16_t& pid) {
  const auto colon = text.find(':');
  auto hex = [](std::string_view part, std::uint16_t& out) {
    if (part.starts_with("0x")) part.remove_prefix(2);
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), out, 16);
    return ec == std::errc{} && end == part.data() + part.size() && !part.empty();
  };
  if (colon == std::string_view::npos || !hex(text.substr(0, colon), vid) || !hex(text.substr(colon + 1), pid)) {
    throw SessionError(ErrorKind::config,
                       fmt::format("{} must be VID:PID in hex, e.g. {} (got '{}')", field, usb_id_string(defaults::kUsbVendorId, defaults::kUsbProductId), text), field);
  }
}

}  // namespace rlgc::session
