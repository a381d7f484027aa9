// SPDX-License-Identifier: GPL-3.0-or-later
#include "live_view.hpp"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace rlgc::cli {

namespace {
constexpr double kLogInterval_s = 10.0;  // not a terminal: a line every 10 s

std::string or_dash(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("   —   ");
}
}  // namespace

LiveView::LiveView(double refresh_hz, bool quiet)
    : tty_(isatty(fileno(stderr)) != 0), quiet_(quiet), interval_s_(tty_ ? 1.0 / refresh_hz : kLogInterval_s) {}

LiveView::~LiveView() { close(); }

double LiveView::interval_s() const { return interval_s_; }

void LiveView::close() {
  if (tty_ && lines_shown_ > 0) fmt::print(stderr, "\n");
  lines_shown_ = 0;
  quiet_ = true;
}

namespace {
/// What the last column says about the model beside its Ω_L.
std::string health_note(const session::GyroSnapshot& g) {
  switch (g.model_health) {
    case ModelHealth::learning: return " (learning)";
    case ModelHealth::blended: return " (model disagrees: blended with the fits)";
    case ModelHealth::fallback: return " (model fails: fell back)";
    case ModelHealth::not_used:
    case ModelHealth::consistent: break;
  }
  return g.learning ? " (learning)" : "";
}
}  // namespace

std::vector<std::string> LiveView::render(const session::SessionSnapshot& s) const {
  std::vector<std::string> lines;
  lines.push_back(fmt::format("rlgc bench  {}  {:.1f} s{}  (Ctrl-C ends the session)", source_, s.card_s,
                              s.duration_s > 0.0 ? fmt::format(" of {:g} s", s.duration_s) : std::string()));
  lines.push_back(fmt::format("  events {:>12}  {:6.3f} M/s   gaps {}   dropped {}   recorder queue max {} events{}",
                              s.events, s.events_per_s / 1e6, s.gaps, s.dropped, s.max_queue_events,
                              s.recording.empty() ? std::string() : "  -> " + s.recording));
  lines.push_back("  gyro            turns   angle unc (deg)  comp (deg)   ARW unc   comp (deg/√h)   Ω_L learned");
  for (const session::GyroSnapshot& g : s.gyros) {
    lines.push_back(fmt::format("  {:<12} {:>8}   {:>14} {:>11}   {}  {}      {}{}", g.serial, g.turnarounds,
                                or_dash(g.angle_uncompensated_deg, "{:+.6f}"), or_dash(g.angle_compensated_deg, "{:+.6f}"),
                                or_dash(g.arw_uncompensated_deg_rth, "{:.5f}"),
                                or_dash(g.arw_compensated_deg_rth, "{:.5f}"),
                                or_dash(g.lockin_deg_per_s, "{:.4f} deg/s"), health_note(g)));
  }
  return lines;
}

void LiveView::on_snapshot(const session::SessionSnapshot& s) {
  if (quiet_) return;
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

ProgressView::ProgressView(const char* what) : what_(what), enabled_(isatty(fileno(stderr)) != 0) {}

ProgressView::~ProgressView() { clear(); }

void ProgressView::on_snapshot(const session::SessionSnapshot& s) {
  if (!enabled_) return;
  const double total = s.duration_s > 0.0 ? s.duration_s : s.card_s;
  fmt::print(stderr, "\r{} {:.1f}/{:.1f} s ({:.0f} %)", what_, s.card_s, total,
             total > 0.0 ? 100.0 * s.card_s / total : 0.0);
  std::fflush(stderr);
  shown_ = true;
}

void ProgressView::clear() {
  if (shown_) fmt::print(stderr, "\r\033[K");
  shown_ = false;
}

}  // namespace rlgc::cli
