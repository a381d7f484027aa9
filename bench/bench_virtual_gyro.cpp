// SPDX-License-Identifier: GPL-3.0-or-later
// Speed of the virtual gyro + card: simulated seconds per wall second (real-time factor)
// and events per second, for one 28 cm gyro on a 100 MHz card. Run on one core:
//   taskset -c 0 build/bench/bench_virtual_gyro
#include <benchmark/benchmark.h>

#include "rlgc/daq/virtual/virtual_card.hpp"

namespace {

using rlgc::EventBlock;
using rlgc::sim::GyroParams;
using rlgc::sim::VirtualCard;
using rlgc::sim::VirtualCardConfig;

constexpr double kSimulated_s = 1.0;

void run_card(benchmark::State& state, const VirtualCardConfig& config) {
  double simulated_s = 0.0;
  double events = 0.0;
  for (auto _ : state) {
    VirtualCard card(config);
    EventBlock block;
    while (card.read(block)) events += static_cast<double>(block.events.size());
    simulated_s += config.duration_s;
    benchmark::DoNotOptimize(block.events.data());
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["events_per_s"] = benchmark::Counter(events, benchmark::Counter::kIsRate);
}

VirtualCardConfig paper_default() {
  VirtualCardConfig c;  // 28 cm triangle, Ω_L 0.05 deg/s, 400 Hz × 100 deg/s, 5 % dither noise
  c.clock_hz = 100e6;
  c.duration_s = kSimulated_s;
  return c;
}

void BM_VirtualCard_28cm_100MHz_PaperModel(benchmark::State& state) {
  run_card(state, paper_default());
}

void BM_VirtualCard_28cm_100MHz_DetectorNoise(benchmark::State& state) {
  VirtualCardConfig c = paper_default();
  c.gyros[0].detector.noise_rms = 0.02;
  c.gyros[0].detector.noise_bandwidth_hz = 5e6;
  c.gyros[0].detector.hysteresis = 0.01;
  c.jitter_s = 1e-9;
  run_card(state, c);
}

void BM_VirtualCard_28cm_20MHz_PaperModel(benchmark::State& state) {
  VirtualCardConfig c = paper_default();
  c.clock_hz = 20e6;
  run_card(state, c);
}

void BM_VirtualCard_ThreeGyros_34cm(benchmark::State& state) {
  VirtualCardConfig c = paper_default();
  GyroParams g;
  g.perimeter_m = 0.34;
  c.gyros = {g, g, g};
  run_card(state, c);
}

}  // namespace

BENCHMARK(BM_VirtualCard_28cm_100MHz_PaperModel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VirtualCard_28cm_100MHz_DetectorNoise)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VirtualCard_28cm_20MHz_PaperModel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VirtualCard_ThreeGyros_34cm)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
