// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Runs a shell command for a test and keeps what it printed (stdout and stderr together)
// and its exit status: how the end-to-end tests drive rlgc and rlgc-gui.
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace rlgc::test {

struct CommandRun {
  int status = -1;     ///< the exit status; -1 if it did not exit normally or could not start
  std::string output;  ///< stdout and stderr together
};

inline CommandRun run_command(const std::string& command) {
  CommandRun r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) r.output += buf;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace rlgc::test
