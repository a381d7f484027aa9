#pragma once
// The live terminal view of a bench session, redrawn in place a few times a second when a
// person is watching (a terminal); in a log (not a terminal), one status line now and then.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace rlgc::cli {

struct LiveGyro {
  std::string serial;
  std::uint64_t events = 0;
  std::uint64_t turnarounds = 0;
  double angle_uncompensated_deg = 0.0;  ///< since the start of the session
  double angle_compensated_deg = 0.0;
  std::optional<double> arw_uncompensated_deg_rth;  ///< nullopt until enough data
  std::optional<double> arw_compensated_deg_rth;
  std::optional<double> lockin_deg_per_s;  ///< learned (model estimator)
  bool learning = false;
};

struct LiveStatus {
  std::string source;  ///< "virtual gyro (paced)", "usb EMU-0001, firmware 1.0, 100 MHz"
  double card_s = 0.0;
  double wall_s = 0.0;
  double duration_s = 0.0;  ///< 0: until Ctrl-C
  std::uint64_t events = 0;
  double events_per_s = 0.0;  ///< over the last refresh
  std::uint64_t gaps = 0;
  std::uint64_t dropped = 0;  ///< events the recorder could not keep up with
  std::size_t max_queue_events = 0;
  std::string recording;  ///< path, "" if none
  std::vector<LiveGyro> gyros;
};

class LiveView {
 public:
  /// `refresh_hz`: redraws per second on a terminal.
  LiveView(double refresh_hz, bool quiet);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// True if a redraw is due (so the caller computes the costlier figures only then).
  [[nodiscard]] bool due() const;
  void show(const LiveStatus& status);
  /// Ends the live area (the next output starts on a fresh line); no more redraws.
  void close();

 private:
  static std::vector<std::string> render(const LiveStatus& s);

  bool tty_;
  bool quiet_;
  std::chrono::steady_clock::duration interval_;
  std::chrono::steady_clock::time_point last_{};
  std::size_t lines_shown_ = 0;
};

}  // namespace rlgc::cli
