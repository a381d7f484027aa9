// SPDX-License-Identifier: GPL-3.0-or-later
// The window's frame time: drain + pyramids + every replot, 1600×1000 offscreen, three 34 cm
// gyros with 10 minutes of card time in view. A 630 s session of the virtual card is run
// first (as fast as it goes) and its results kept; the window is given the first 600 s at
// once, then one 40 ms slice per frame (25 Hz, as live), and each of those frames is timed.
//   taskset -c 0,1 build/bench/bench_gui
// Targets (issue 11): p99 ≤ 25 ms; points drawn ≤ 4 × plot width per trace.
#include <benchmark/benchmark.h>

#include <QApplication>
#include <QStandardPaths>

#include <algorithm>
#include <memory>
#include <mutex>
#include <vector>

#include "main_window.hpp"
#include "rlgc/session/session.hpp"

namespace {

using namespace rlgc;

constexpr double kInView_s = 600.0;
constexpr double kLive_s = 30.0;       // timed: this much card time after the first 600 s
constexpr double kFrame_s = 1.0 / 25.0;
constexpr double kPerimeter_m = 0.34;
constexpr int kWidth_px = 1600;
constexpr int kHeight_px = 1000;

/// Everything the window's inbox would have received, in order.
struct Recorded : session::SessionObserver {
  session::SessionStart start;
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  std::vector<TurnaroundTruth> truth;
  [[nodiscard]] std::string_view name() const override { return "bench recorder"; }
  void on_block(const EventBlock& b) override { truth.insert(truth.end(), b.turnarounds.begin(), b.turnarounds.end()); }
  void on_results(std::size_t compensator, std::span<const TurnaroundRecord> t, std::span<const AngleSample> a) override {
    if (compensator != 0) return;
    turns.insert(turns.end(), t.begin(), t.end());
    angles.insert(angles.end(), a.begin(), a.end());
  }
};

std::shared_ptr<Recorded> record() {
  session::SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = session::Pacing::max;
  sim::GyroParams g;
  g.perimeter_m = kPerimeter_m;
  c.source.simulator.gyros = {g, g, g};
  c.duration_s = kInView_s + kLive_s;
  c.summarize = false;
  auto r = std::make_shared<Recorded>();
  session::Session s(c);
  s.subscribe(r);
  r->start = s.start();
  (void)s.run();
  return r;
}

/// The records with time in [t0, t1), from `from` on (the vectors are in time order per gyro
/// and interleaved by block, so a running index per vector is enough).
template <class T>
void slice(const std::vector<T>& all, std::size_t& from, double t1, std::vector<T>& out) {
  while (from < all.size() && all[from].time_s < t1) out.push_back(all[from++]);
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(static_cast<std::size_t>(p * static_cast<double>(v.size())), v.size() - 1)];
}

void BM_FrameTime(benchmark::State& state) {
  static const std::shared_ptr<Recorded> rec = record();
  for (auto _ : state) {
    session::SessionConfig base;
    gui::MainWindow w(base, 25.0, false);
    w.resize(kWidth_px, kHeight_px);
    w.show();
    w.follow_last(kInView_s);
    w.begin_view(rec->start);
    std::size_t it = 0, ia = 0, ix = 0;
    gui::Inbox inbox;
    slice(rec->turns, it, kInView_s, inbox.turns);
    slice(rec->angles, ia, kInView_s, inbox.angles);
    slice(rec->truth, ix, kInView_s, inbox.truth);
    w.frame_with(inbox);
    const std::size_t untimed = w.frame_stats().frame_ms.size();
    for (double t = kInView_s + kFrame_s; t <= kInView_s + kLive_s; t += kFrame_s) {
      inbox.clear();
      slice(rec->turns, it, t, inbox.turns);
      slice(rec->angles, ia, t, inbox.angles);
      slice(rec->truth, ix, t, inbox.truth);
      w.frame_with(inbox);
      QApplication::processEvents();  // queued replots, the Allan worker's result
    }
    const std::vector<double> ms(w.frame_stats().frame_ms.begin() + static_cast<std::ptrdiff_t>(untimed),
                                 w.frame_stats().frame_ms.end());
    state.counters["frames"] = static_cast<double>(ms.size());
    state.counters["frame_ms_p50"] = percentile(ms, 0.50);
    state.counters["frame_ms_p99"] = percentile(ms, 0.99);
    state.counters["frame_ms_max"] = percentile(ms, 1.0);
    state.counters["most_points_in_a_trace"] = static_cast<double>(w.frame_stats().most_points);
    state.counters["plot_width_px"] = w.frame_stats().plot_width_px;
    state.counters["points_per_px"] =
        static_cast<double>(w.frame_stats().most_points) / std::max(1, w.frame_stats().plot_width_px);
  }
}
BENCHMARK(BM_FrameTime)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  QApplication::setOrganizationName("rlgc-bench");
  QStandardPaths::setTestModeEnabled(true);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
