// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Gyro profiles as human-editable TOML files (schema "rlgc.gyro-profile", version 1;
// docs/gyro-profile.md). Reading checks every key and type and says where a problem is
// (FILE:LINE:COLUMN); a newer schema is refused; an unknown key is a warning, not an error.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rlgc/calib/gyro_profile.hpp"

namespace rlgc::calib {

/// A profile that cannot be used, in one line: "FILE:LINE:COLUMN: what".
class ProfileError : public std::runtime_error {
 public:
  ProfileError(std::string file, std::uint32_t line, std::uint32_t column, const std::string& what);
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] std::uint32_t line() const { return line_; }
  [[nodiscard]] std::uint32_t column() const { return column_; }

 private:
  std::string file_;
  std::uint32_t line_;
  std::uint32_t column_;
};

/// A profile as read, with what a recording needs to embed it.
struct LoadedProfile {
  GyroProfile profile;
  std::string source;                 ///< the file's path (or the name given with the text)
  std::string text;                   ///< the TOML exactly as read
  std::string hash;                   ///< profile_hash(text)
  std::vector<std::string> warnings;  ///< "FILE:LINE:COLUMN: unknown key … (ignored)"
};

/// Throws ProfileError (bad TOML, wrong type, bad value, missing serial, other schema).
LoadedProfile parse_profile(std::string_view text, const std::string& source);
/// Throws ProfileError, also when the file cannot be read.
LoadedProfile load_profile(const std::filesystem::path& path);
/// Every *.toml in `dir`, in name order; throws ProfileError for the first bad one.
std::vector<LoadedProfile> load_profile_dir(const std::filesystem::path& dir);

/// The profile as a commented TOML file (only the values it has). parse_profile of the
/// result gives the same profile back.
std::string to_toml(const GyroProfile& profile);

/// XXH3-64 of the text, 16 lower-case hex digits: identifies the exact file a session used.
std::string profile_hash(std::string_view text);

/// "SERIAL-YYYYMMDD.toml"; characters a file name should not hold become '_'.
std::string profile_file_name(const std::string& serial, const std::string& date_yyyymmdd);

}  // namespace rlgc::calib
