// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Errors the session engine defines. A front end maps them to what it shows: the CLI to a
// one-line message and an exit status, the GUI to a sentence in the window.
#include <stdexcept>
#include <string>

namespace rlgc::session {

enum class ErrorKind {
  config,  ///< a setting, a profile or an input file is not usable (the user can fix it)
  source,  ///< the source cannot be opened or used: no card, no permission, card refuses
  io,      ///< reading or writing failed during the session (disk full, I/O error)
};

class SessionError : public std::runtime_error {
 public:
  /// `field` names the setting at fault in the front ends' vocabulary ("source", "output",
  /// "profile", "duration", …); the message then starts with it ("source must be …").
  SessionError(ErrorKind kind, const std::string& message, std::string field = {})
      : std::runtime_error(message), kind_(kind), field_(std::move(field)) {}

  [[nodiscard]] ErrorKind kind() const { return kind_; }
  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  ErrorKind kind_;
  std::string field_;
};

}  // namespace rlgc::session
