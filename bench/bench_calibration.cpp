// SPDX-License-Identifier: GPL-3.0-or-later
// The cost of calibration against one plain replay of the same file, in the same run:
// a 600 s recording of one 28 cm gyro (100 MHz), the default grid (joint and model × skip
// 0–4 × fit 4–16 and 18–24, then the forgetting factor), with 1 and 2 jobs.
//   taskset -c 0,1 build/bench/bench_calibration
// Targets (issue 10): the default sweep at most 15× one plain replay; 2 jobs ≥ 1.7× 1 job.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

#include "rlgc/session/calibration_run.hpp"
#include "rlgc/session/session.hpp"

namespace {

using namespace rlgc;

constexpr double kRecorded_s = 600.0;
double g_replay_s = 0.0;
double g_calibrate_1_s = 0.0;

const std::string& recording() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "rlgc_bench_calibration.rlg").string();
    session::SessionConfig c;
    c.source.spec = "sim";
    c.source.pacing = session::Pacing::max;
    c.duration_s = kRecorded_s;
    c.summarize = false;
    c.compensators.clear();
    c.recording.enabled = true;
    c.recording.path = p;
    session::Session s(c);
    (void)s.run();
    return p;
  }();
  return path;
}

double seconds_of(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_PlainReplay(benchmark::State& state) {
  const std::string& file = recording();
  for (auto _ : state) {
    g_replay_s = seconds_of([&] {
      session::SessionConfig c;
      c.source.spec = "replay:" + file;
      session::Session s(c);
      benchmark::DoNotOptimize(s.run().events);
    });
  }
  state.counters["replay_s"] = g_replay_s;
}

void BM_Calibrate(benchmark::State& state) {
  const std::string& file = recording();
  const auto jobs = static_cast<unsigned>(state.range(0));
  const auto out = std::filesystem::temp_directory_path() / "rlgc_bench_calibration_out";
  double wall = 0.0;
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    std::filesystem::create_directories(out);
    session::CalibrateConfig c;
    c.recordings = {file};
    c.jobs = jobs;
    c.output_dir = out.string();
    c.date_utc = "2026-12-15T00:00:00Z";
    wall = seconds_of([&] { benchmark::DoNotOptimize(session::run_calibration(c).complete); });
  }
  if (jobs == 1) g_calibrate_1_s = wall;
  state.counters["calibrate_s"] = wall;
  if (g_replay_s > 0.0) state.counters["x_plain_replay"] = wall / g_replay_s;
  if (jobs > 1 && g_calibrate_1_s > 0.0) state.counters["speedup_vs_1_job"] = g_calibrate_1_s / wall;
}

}  // namespace

BENCHMARK(BM_PlainReplay)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_Calibrate)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
