#include "live_view.hpp"

#include <unistd.h>

#include <fmt/format.h>

namespace rlgc::cli {

namespace {
constexpr auto kLogInterval = std::chrono::seconds(10);  // not a terminal: a line every 10 s

std::string or_dash(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("   —   ");
}
}  // namespace

LiveView::LiveView(double refresh_hz, bool quiet)
    : tty_(isatty(fileno(stderr)) != 0),
      quiet_(quiet),
      interval_(tty_ ? std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(1.0 / refresh_hz))
                     : std::chrono::duration_cast<std::chrono::steady_clock::duration>(kLogInterval)) {}

LiveView::~LiveView() { close(); }

void LiveView::close() {
  if (tty_ && lines_shown_ > 0) fmt::print(stderr, "\n");
  lines_shown_ = 0;
  quiet_ = true;
}

bool LiveView::due() const { return !quiet_ && std::chrono::steady_clock::now() - last_ >= interval_; }

std::vector<std::string> LiveView::render(const LiveStatus& s) {
  std::vector<std::string> lines;
  lines.push_back(fmt::format("rlgc bench  {}  {:.1f} s{}  (Ctrl-C ends the session)", s.source, s.card_s,
                              s.duration_s > 0.0 ? fmt::format(" of {:g} s", s.duration_s) : std::string()));
  lines.push_back(fmt::format("  events {:>12}  {:6.3f} M/s   gaps {}   dropped {}   recorder queue max {} events{}",
                              s.events, s.events_per_s / 1e6, s.gaps, s.dropped, s.max_queue_events,
                              s.recording.empty() ? std::string() : "  -> " + s.recording));
  lines.push_back("  gyro            turns   angle unc (deg)  comp (deg)   ARW unc   comp (deg/√h)   Ω_L learned");
  for (const LiveGyro& g : s.gyros) {
    lines.push_back(fmt::format("  {:<12} {:>8}   {:>+14.6f} {:>+11.6f}   {}  {}      {}{}", g.serial, g.turnarounds,
                                g.angle_uncompensated_deg, g.angle_compensated_deg,
                                or_dash(g.arw_uncompensated_deg_rth, "{:.5f}"),
                                or_dash(g.arw_compensated_deg_rth, "{:.5f}"),
                                or_dash(g.lockin_deg_per_s, "{:.4f} deg/s"), g.learning ? " (learning)" : ""));
  }
  return lines;
}

void LiveView::show(const LiveStatus& s) {
  if (quiet_) return;
  last_ = std::chrono::steady_clock::now();
  if (!tty_) {
    fmt::print(stderr, "bench {:.1f} s: {} events ({:.3f} M/s), {} gaps, {} dropped\n", s.card_s, s.events,
               s.events_per_s / 1e6, s.gaps, s.dropped);
    return;
  }
  const std::vector<std::string> lines = render(s);
  if (lines_shown_ > 0) fmt::print(stderr, "\r\033[{}A", lines_shown_ - 1);  // back to the first line
  for (std::size_t i = 0; i < lines.size(); ++i) {
    fmt::print(stderr, "\r\033[K{}{}", lines[i], i + 1 < lines.size() ? "\n" : "");
  }
  std::fflush(stderr);
  lines_shown_ = lines.size();
}

}  // namespace rlgc::cli
