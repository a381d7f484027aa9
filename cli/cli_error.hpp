// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One-line errors that name the flag at fault.
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace rlgc::cli {

/// A usage error: main() prints it on one line and exits with status 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Ends the command with this exit status after its output is complete (a --check that
/// failed: 1; a run stopped by Ctrl-C: 130).
struct ExitStatus {
  int code = 0;
};

/// Turns a validation message that starts with an option's name ("length must be …") into
/// one that names the flag ("--length must be …").
inline std::string name_flag(const CLI::App& app, const std::string& message) {
  const std::string word = message.substr(0, message.find_first_of(" :("));
  if (app.get_option_no_throw("--" + word) != nullptr) return "--" + message;
  return message;
}

}  // namespace rlgc::cli
