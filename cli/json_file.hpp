// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// JSON output files are opened before any work starts, so an unwritable path fails at once
// instead of after a long run.
#include <fstream>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace rlgc::cli {

class JsonFile {
 public:
  /// Throws UsageError naming `flag` if the path cannot be opened for writing.
  JsonFile(const std::string& flag, const std::string& path);
  /// Throws std::runtime_error if the write fails (disk full, I/O error).
  void write(const nlohmann::json& value);
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string flag_;
  std::string path_;
  std::ofstream out_;
};

/// Opens the file only if a path was given.
std::optional<JsonFile> open_json(const std::string& flag, const std::string& path);

}  // namespace rlgc::cli
