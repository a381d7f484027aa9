// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Which source a session reads: auto | sim | usb[:SERIAL] | sigrok:DRIVER[:KEY=VALUE…] |
// replay:FILE | FILE, where FILE is a recording (.rlg), a PicoQuant PTU file or a sigrok
// session file (.sr), told apart by their magic bytes.
#include <cstdint>
#include <string>
#include <string_view>

namespace rlgc::session {

struct SourceSpec {
  enum class Kind { automatic, sim, usb, sigrok, file };
  Kind kind = Kind::automatic;
  std::string serial;  ///< usb: the card wanted ("" any)
  std::string file;    ///< file: the recording, PTU or sigrok file
  std::string sigrok;  ///< sigrok: what follows "sigrok:" (driver and settings)
};

/// Throws SessionError(config, field "source").
SourceSpec parse_source_spec(std::string_view text);

enum class FileKind { recording, ptu, sigrok, unknown };
/// By the first bytes of the file; unknown also when it cannot be read.
FileKind detect_file_kind(const std::string& path);

/// "24M", "12.5 MHz", "1000000" -> Hz (as sigrok writes rates); throws SessionError(config).
double parse_samplerate(std::string_view text);

/// ids -> "1209:4c47" (hex), as parse_usb_id reads them.
std::string usb_id_string(std::uint16_t vendor_id, std::uint16_t product_id);
/// "1209:4c47" (hex) -> ids; throws SessionError(config, `field`).
void parse_usb_id(std::string_view text, const std::string& field, std::uint16_t& vendor_id,
                  std::uint16_t& product_id);

}  // namespace rlgc::session
