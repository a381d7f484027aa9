// SPDX-License-Identifier: GPL-3.0-or-later
// Host-side cost of the USB stream: decoding card packets (header checks, 40→64-bit ticks,
// sequence and overflow bookkeeping) for a three-gyro card (34 cm, 100 MHz), as packets of
// 10 ms the way the card sends them. The live rate of that card is ≈ 1.4 M events/s.
//   taskset -c 0 build/bench/bench_usb_decode
#include <benchmark/benchmark.h>

#include <vector>

#include "rlgc/daq/usb/packet_decoder.hpp"
#include "rlgc/daq/usb/wire_protocol.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace {

using namespace rlgc;

constexpr double kStream_s = 2.0;
constexpr std::size_t kRecordsPerPacket = 8189;  // + the time marker = the card's default

struct Stream {
  std::vector<std::vector<std::uint8_t>> transfers;
  std::size_t events = 0;
};

const Stream& stream() {
  static const Stream s = [] {
    sim::VirtualCardConfig c;
    c.duration_s = kStream_s;
    sim::GyroParams g;
    g.perimeter_m = 0.34;
    c.gyros = {g, g, g};
    sim::VirtualCard card(c);
    Stream r;
    EventBlock b;
    std::uint32_t sequence = 0;
    while (card.read(b)) {
      for (std::size_t at = 0; at < b.events.size(); at += kRecordsPerPacket) {
        const std::size_t n = std::min(kRecordsPerPacket, b.events.size() - at);
        std::vector<std::uint8_t> t;
        usb::PacketWriter::append(t, sequence++, 0, std::span(b.events).subspan(at, n),
                                  at + n == b.events.size() ? b.complete_until_tick : b.events[at + n - 1].tick);
        r.transfers.push_back(std::move(t));
      }
      r.events += b.events.size();
    }
    return r;
  }();
  return s;
}

void BM_DecodeCardStream(benchmark::State& state) {
  const Stream& s = stream();
  EventBlock block;
  for (auto _ : state) {
    usb::PacketDecoder decoder(9);
    for (const auto& t : s.transfers) {
      block.clear();
      decoder.feed(t, block);
      benchmark::DoNotOptimize(block.events.data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * s.events));
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * kStream_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeCardStream)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
