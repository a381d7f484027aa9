// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// An empty directory of the test's own under the system's temporary directory.
#include <filesystem>
#include <string>

namespace rlgc::test {

/// TMPDIR/`name`, emptied and made again.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace rlgc::test
