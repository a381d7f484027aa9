// SPDX-License-Identifier: GPL-3.0-or-later
// Recording throughput. Write: a three-gyro session (34 cm, 100 MHz, 10 s) held in memory
// through the writer thread to a file (fsync never). Replay: the file (page cache) through
// the reader alone, and through the reader and the model compensator.
//   taskset -c 0 build/bench/bench_recording
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/replay/replay_source.hpp"
#include "rlgc/session/session.hpp"

namespace {

using namespace rlgc;

constexpr double kRecorded_s = 10.0;

struct Session {
  SourceInfo info;
  std::vector<EventBlock> blocks;
  std::vector<double> k;
  std::size_t events = 0;
  rec::RecordingMetadata metadata;
};

const Session& session() {
  static const Session s = [] {
    sim::VirtualCardConfig c;
    c.duration_s = kRecorded_s;
    sim::GyroParams g;
    g.perimeter_m = 0.34;
    c.gyros = {g, g, g};
    sim::VirtualCard card(c);
    Session r;
    r.info = card.info();
    r.metadata.source_kind = "sim";
    r.metadata.channels = card.info().channels;
    for (std::size_t i = 0; i < c.gyros.size(); ++i) {
      r.k.push_back(c.gyros[i].k_fringes_per_rad());
      rec::RecordedGyro rg;
      rg.serial = card.info().gyro_serials[i];
      rg.k_fringes_per_rad = c.gyros[i].k_fringes_per_rad();
      rg.dither_freq_hz = c.gyros[i].dither_freq_hz;
      r.metadata.gyros.push_back(rg);
    }
    EventBlock b;
    while (card.read(b)) {
      r.events += b.events.size();
      r.blocks.push_back(b);
    }
    return r;
  }();
  return s;
}

std::string bench_file() {
  return (std::filesystem::temp_directory_path() / "rlgc_bench_recording.rlg").string();
}

void BM_Write(benchmark::State& state) {
  const Session& s = session();
  rec::WriterOptions wo;
  wo.fsync = rec::FsyncPolicy::never;
  for (auto _ : state) {
    rec::RecordingWriter w(bench_file(), s.metadata, s.info.clock, wo);
    for (const EventBlock& b : s.blocks) w.push(b);
    benchmark::DoNotOptimize(w.close().bytes);
  }
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(s.events), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bytes_per_event"] =
      static_cast<double>(std::filesystem::file_size(bench_file())) / static_cast<double>(s.events);
  // A three-gyro live session makes ≈ 3 × 0.46 M events/s.
  state.counters["x_three_gyro_live_rate"] = benchmark::Counter(
      static_cast<double>(s.events) / (3 * 0.46e6), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ReplayRead(benchmark::State& state) {
  for (auto _ : state) {
    rec::ReplaySource src(bench_file());
    EventBlock b;
    std::size_t n = 0;
    while (src.read(b)) n += b.events.size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(session().events), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ReplayCompensate(benchmark::State& state) {
  // What `rlgc replay FILE --estimator model` does, through the session engine (its summary
  // maths left out: state.range(0) = 0), or with it (1).
  const Session& s = session();
  for (auto _ : state) {
    session::SessionConfig c;
    c.source.spec = "replay:" + bench_file();
    c.overrides.estimator.kind = EstimatorKind::model;
    c.summarize = state.range(0) != 0;
    session::Session run(c);
    benchmark::DoNotOptimize(run.run().events);
  }
  state.SetLabel(state.range(0) != 0 ? "with summary" : "stream only");
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(s.events), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

// Write first: the replay benchmarks read its file.
BENCHMARK(BM_Write)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReplayRead)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReplayCompensate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
