// SPDX-License-Identifier: GPL-3.0-or-later
// Compensator throughput on events held in memory, per estimator, next to the time to merely
// read the same events (route each one to its gyro and touch it). One 34 cm gyro, 100 MHz;
// the dither-free angle from the pick-off, and for the model also from the edges' fit.
//   taskset -c 0 build/bench/bench_compensator
#include <benchmark/benchmark.h>

#include <vector>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace {

using namespace rlgc;

constexpr double kRecorded_s = 10.0;

struct Recording {
  SourceInfo info;
  std::vector<EventBlock> blocks;
  double k = 0.0;
  std::size_t events = 0;
};

const Recording& recording() {
  static const Recording rec = [] {
    sim::VirtualCardConfig c;
    c.duration_s = kRecorded_s;
    c.gyros[0].perimeter_m = 0.34;
    sim::VirtualCard card(c);
    Recording r;
    r.info = card.info();
    r.k = c.gyros[0].k_fringes_per_rad();
    EventBlock b;
    while (card.read(b)) {
      r.events += b.events.size();
      b.turnarounds.clear();
      b.error_samples.clear();
      r.blocks.push_back(b);
    }
    return r;
  }();
  return rec;
}

void BM_ReadEvents(benchmark::State& state) {
  const Recording& rec = recording();
  const ChannelMap& map = rec.info.channels;
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (const EventBlock& b : rec.blocks) {
      for (const CrossingEvent& e : b.events) {
        const auto route = map.route(e.channel);
        sum += e.tick + (route ? route->gyro : 0U) + static_cast<std::uint64_t>(e.edge);
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(rec.events), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Compensate(benchmark::State& state) {
  const Recording& rec = recording();
  const auto kind = static_cast<EstimatorKind>(state.range(0));
  const auto angle = static_cast<AngleSource>(state.range(1));
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  for (auto _ : state) {
    GyroCompensatorConfig g;
    g.estimator.kind = kind;
    g.k_fringes_per_rad = rec.k;
    g.angle_source = angle;
    Compensator comp(rec.info.channels, rec.info.clock, {g});
    for (const EventBlock& b : rec.blocks) {
      comp.process(b);
      turns.clear();
      angles.clear();
      comp.take(turns, angles);
    }
    benchmark::DoNotOptimize(turns.data());
  }
  state.SetLabel(std::string(to_string(kind)) + ", angle from the " + std::string(to_string(angle)));
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(rec.events), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_ReadEvents)->Unit(benchmark::kMillisecond)->UseRealTime();
constexpr int kPickoff = static_cast<int>(AngleSource::pickoff);
constexpr int kEdges = static_cast<int>(AngleSource::edges);
BENCHMARK(BM_Compensate)
    ->Args({static_cast<int>(EstimatorKind::none), kPickoff})
    ->Args({static_cast<int>(EstimatorKind::paper), kPickoff})
    ->Args({static_cast<int>(EstimatorKind::joint), kPickoff})
    ->Args({static_cast<int>(EstimatorKind::model), kPickoff})
    ->Args({static_cast<int>(EstimatorKind::model), kEdges})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
