// SPDX-License-Identifier: GPL-3.0-or-later
// Edge extraction from sampled logic: a 24 MHz, 8-channel capture of two virtual 28 cm gyros
// (A, B, pick-off each: what an fx2lafw analyzer sees), in samples per second on one core.
// Target: at least 10 × the sample rate (240 M samples/s). Also the whole path through
// libsigrok from a session file (unzip, datafeed, extraction). Run on one core:
//   taskset -c 0 build/bench/bench_sigrok
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "rlgc/daq/sigrok/logic_edges.hpp"
#include "rlgc/daq/sigrok/sigrok_source.hpp"
#include "rlgc/daq/sigrok/sr_writer.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace {

using namespace rlgc;

constexpr double kRate_hz = 24e6;
constexpr double kCapture_s = 1.0;

/// The virtual card's edges as an analyzer samples them: a channel's level changes at the
/// first sample at or after its edge.
const std::vector<std::uint8_t>& capture() {
  static const std::vector<std::uint8_t> bytes = [] {
    sim::VirtualCardConfig c;
    c.clock_hz = 100e6;
    c.duration_s = kCapture_s;
    c.gyros.resize(2);
    sim::VirtualCard card(c);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(kRate_hz * kCapture_s), 0);
    std::uint8_t level = 0;
    std::size_t at = 0;
    EventBlock b;
    while (card.read(b)) {
      for (const CrossingEvent& e : b.events) {
        const auto s = std::min(out.size(), static_cast<std::size_t>(std::ceil(static_cast<double>(e.tick) * kRate_hz / c.clock_hz)));
        while (at < s) out[at++] = level;
        level = static_cast<std::uint8_t>(e.edge == Edge::rising ? level | (1U << e.channel) : level & ~(1U << e.channel));
      }
    }
    while (at < out.size()) out[at++] = level;
    return out;
  }();
  return bytes;
}

void BM_LogicEdges_24MHz_8ch_TwoGyros(benchmark::State& state) {
  const std::vector<std::uint8_t>& data = capture();
  const std::vector<unsigned> channels = {0, 1, 2, 3, 4, 5};
  std::vector<CrossingEvent> out;
  out.reserve(1 << 22);
  double samples = 0, edges = 0;
  for (auto _ : state) {
    sigrok::LogicEdgeExtractor x(channels, 1);
    constexpr std::size_t kPacket = 1 << 19;  // libsigrok's packets are of this order
    for (std::size_t at = 0; at < data.size(); at += kPacket) {
      out.clear();
      x.feed(std::span<const std::uint8_t>(data).subspan(at, std::min(kPacket, data.size() - at)), out);
      edges += static_cast<double>(out.size());
    }
    samples += static_cast<double>(data.size());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["x_realtime_24MHz"] = benchmark::Counter(samples / kRate_hz, benchmark::Counter::kIsRate);
  state.counters["edges_per_s"] = benchmark::Counter(edges, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LogicEdges_24MHz_8ch_TwoGyros)->Unit(benchmark::kMillisecond);

// The same capture from a session file through libsigrok (its unzip and datafeed included).
void BM_SigrokFile_24MHz_TwoGyros(benchmark::State& state) {
  const std::string path = (std::filesystem::temp_directory_path() / "rlgc_bench_sigrok.sr").string();
  {
    const std::vector<std::uint8_t>& data = capture();
    sigrok::SrzipWriter w(path, kRate_hz, kRate_hz,
                          {{0, "0.A"}, {1, "0.B"}, {2, "0.P"}, {3, "1.A"}, {4, "1.B"}, {5, "1.P"}});
    std::vector<CrossingEvent> ev;
    sigrok::LogicEdgeExtractor x({0, 1, 2, 3, 4, 5}, 1);
    x.feed(data, ev);
    w.add(ev);
    w.finish(data.size() - 1);
  }
  double samples = 0;
  for (auto _ : state) {
    sigrok::SigrokSourceOptions o;
    o.file = path;
    sigrok::SigrokSource src(o);
    EventBlock b;
    while (src.read(b)) benchmark::DoNotOptimize(b.events.data());
    samples += static_cast<double>(src.samples());
  }
  state.counters["samples_per_s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["x_realtime_24MHz"] = benchmark::Counter(samples / kRate_hz, benchmark::Counter::kIsRate);
  std::filesystem::remove(path);
}
BENCHMARK(BM_SigrokFile_24MHz_TwoGyros)->Unit(benchmark::kMillisecond)->UseRealTime();  // the work is on libsigrok's thread

}  // namespace

BENCHMARK_MAIN();
