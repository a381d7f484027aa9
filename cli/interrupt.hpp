#pragma once
// Ctrl-C for live sessions: the first SIGINT/SIGTERM sets a flag the session polls (so it
// ends cleanly: file closed, summary printed); a second one kills as usual.
#include <atomic>

namespace rlgc::cli {

/// Installs the handlers (idempotent) and returns the flag.
const std::atomic<bool>& interrupt_flag();

}  // namespace rlgc::cli
