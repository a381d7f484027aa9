#pragma once
// Progress of long runs on stderr, only when a person is watching (stderr is a terminal).
#include <chrono>
#include <cstdio>

#include <fmt/format.h>
#include <unistd.h>

namespace rlgc::cli {

class Progress {
 public:
  explicit Progress(const char* what) : what_(what), enabled_(isatty(fileno(stderr)) != 0) {}

  void update(double done, double total) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < kInterval) return;
    last_ = now;
    fmt::print(stderr, "\r{} {:.1f}/{:.1f} s ({:.0f} %)", what_, done, total, 100.0 * done / total);
    std::fflush(stderr);
    shown_ = true;
  }
  ~Progress() {
    if (shown_) fmt::print(stderr, "\r\033[K");
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

 private:
  static constexpr std::chrono::milliseconds kInterval{250};
  const char* what_;
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace rlgc::cli
