// SPDX-License-Identifier: GPL-3.0-or-later
#include "stop_signal.hpp"

#include <pthread.h>

#include <csignal>
#include <ctime>

namespace rlgc::cli {
namespace {

constexpr long kPoll_ns = 100'000'000;  // the watcher looks for its own end this often

/// Sent by the destructor to the watcher so that it ends at once rather than at its next
/// poll (which every command would otherwise wait for on exit, up to kPoll_ns). A real-time
/// signal: no one else sends it, and it is blocked, so it only ever wakes sigtimedwait.
int wake_signal() { return SIGRTMIN; }

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

sigset_t watched_signals() {
  sigset_t set = stop_signals();
  sigaddset(&set, wake_signal());
  return set;
}

}  // namespace

StopOnSignal::StopOnSignal() {
  const sigset_t set = watched_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  watcher_ = std::thread([this, set] {
    const timespec poll{0, kPoll_ns};
    while (!done_.load()) {
      const int sig = sigtimedwait(&set, nullptr, &poll);
      if (sig < 0 || sig == wake_signal()) continue;  // timeout, EINTR or the destructor
      if (!fired_.exchange(true)) {
        source_.request_stop();
        continue;
      }
      // The second one: what the signal does by default, at once.
      std::signal(sig, SIG_DFL);
      pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
      std::raise(sig);
    }
  });
}

StopOnSignal::~StopOnSignal() {
  done_.store(true);
  if (watcher_.joinable()) {
    // Pending until the watcher waits again if it is not waiting now: never lost.
    pthread_kill(watcher_.native_handle(), wake_signal());
    watcher_.join();
  }
  const sigset_t set = watched_signals();
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
}

}  // namespace rlgc::cli
