// SPDX-License-Identifier: GPL-3.0-or-later
#include "json_file.hpp"

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "cli_error.hpp"

namespace rlgc::cli {

JsonFile::JsonFile(const std::string& flag, const std::string& path) : flag_(flag), path_(path) {
  out_.open(path, std::ios::out | std::ios::trunc);
  if (!out_) {
    throw UsageError(fmt::format("{}: cannot write '{}': {}", flag, path, std::strerror(errno)));
  }
}

void JsonFile::write(const nlohmann::json& value) {
  out_ << value.dump(2) << '\n';
  out_.flush();
  if (!out_) {
    throw std::runtime_error(fmt::format("{}: writing '{}' failed: {}", flag_, path_,
                                         std::strerror(errno)));
  }
}

std::optional<JsonFile> open_json(const std::string& flag, const std::string& path) {
  if (path.empty()) return std::nullopt;
  return std::optional<JsonFile>(std::in_place, flag, path);
}

}  // namespace rlgc::cli
