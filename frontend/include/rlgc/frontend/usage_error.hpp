// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One-line errors that name the flag at fault, for every front end.
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace rlgc::frontend {

/// A usage error: a front end shows it on one line (the CLI exits with status 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Turns a validation message that starts with an option's name ("length must be …") into
/// one that names the flag ("--length must be …").
inline std::string name_flag(const CLI::App& app, const std::string& message) {
  const std::string word = message.substr(0, message.find_first_of(" :("));
  if (app.get_option_no_throw("--" + word) != nullptr) return "--" + message;
  return message;
}

}  // namespace rlgc::frontend
