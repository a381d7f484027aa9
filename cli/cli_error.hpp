// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The CLI's errors and exit statuses (the one-line usage error is the front ends' own).
#include "rlgc/frontend/usage_error.hpp"

namespace rlgc::cli {

using frontend::name_flag;
using frontend::UsageError;

/// Ends the command with this exit status after its output is complete (a --check that
/// failed: 1; a run stopped by Ctrl-C: 130).
struct ExitStatus {
  int code = 0;
};

}  // namespace rlgc::cli
