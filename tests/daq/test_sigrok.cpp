// SPDX-License-Identifier: GPL-3.0-or-later
// A logic analyzer as a counter card: the edge extractor against brute force, sigrok's own
// session files (real captures from sigrok-dumps) decoded by rlgc against an independent
// decoder that reads the zip itself and against sigrok's Gray-code decoder output, the
// metadata's bad inputs, and libsigrok's demo device live.
#include <gtest/gtest.h>
#include <zip.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rlgc/core/quadrature_decoder.hpp"
#include "rlgc/daq/sigrok/logic_edges.hpp"
#include "rlgc/daq/sigrok/logic_map.hpp"
#include "rlgc/daq/sigrok/sigrok_source.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"

using namespace rlgc;
using namespace rlgc::sigrok;

namespace {

const std::string kData = RLGC_TEST_DATA "/sigrok/";

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("rlgc_test_sigrok_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/// The test's own zip reader: the logic bytes of a session file without libsigrok.
std::vector<std::uint8_t> raw_logic(const std::string& path) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  EXPECT_NE(z, nullptr);
  std::vector<std::uint8_t> out;
  auto append = [&](const std::string& name) {
    zip_stat_t st;
    if (zip_stat(z, name.c_str(), 0, &st) != 0) return false;
    zip_file_t* f = zip_fopen(z, name.c_str(), 0);
    const std::size_t at = out.size();
    out.resize(at + st.size);
    EXPECT_EQ(zip_fread(f, out.data() + at, st.size), static_cast<zip_int64_t>(st.size));
    zip_fclose(f);
    return true;
  };
  if (!append("logic-1")) {
    for (int n = 1; append("logic-1-" + std::to_string(n)); ++n) {
    }
  }
  zip_discard(z);
  return out;
}

/// Writes a zip of (name, content) members.
void write_zip(const std::string& path, const std::vector<std::pair<std::string, std::string>>& members) {
  std::filesystem::remove(path);
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(z, nullptr);
  std::vector<std::string> keep;  // libzip reads the buffers at close
  keep.reserve(members.size());
  for (const auto& [name, content] : members) {
    keep.push_back(content);
    zip_source_t* s = zip_source_buffer(z, keep.back().data(), keep.back().size(), 0);
    ASSERT_GE(zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE), 0);
  }
  ASSERT_EQ(zip_close(z), 0);
}

struct Decoded {
  std::vector<std::uint64_t> ticks;   // every edge of A or B
  std::vector<std::int64_t> counts;   // quadrature count after it
  std::uint64_t reversals = 0;
  std::uint64_t errors = 0;           // both channels changed in one sample
};

/// The independent decoder: Gray-code state of (A, B) from the raw bytes, ±1 per change.
Decoded decode_raw(const std::vector<std::uint8_t>& data, unsigned a_bit, unsigned b_bit) {
  Decoded d;
  auto state = [&](std::uint8_t s) { return static_cast<int>(((s >> a_bit) & 1U) << 1U | ((s >> b_bit) & 1U)); };
  // Gray order 00 → 01 → 11 → 10 → 00 is one direction.
  constexpr int kOrder[4] = {0, 1, 3, 2};
  int pos_of[4] = {};
  for (int i = 0; i < 4; ++i) pos_of[kOrder[i]] = i;
  int prev = state(data[0]);
  std::int64_t count = 0;
  int last_dir = 0;
  for (std::size_t i = 1; i < data.size(); ++i) {
    const int now = state(data[i]);
    if (now == prev) continue;
    const int step = (pos_of[now] - pos_of[prev] + 4) % 4;
    if (step == 2) {
      ++d.errors;
      d.ticks.push_back(i);
      d.ticks.push_back(i);
    } else {
      const int dir = step == 1 ? 1 : -1;
      if (last_dir != 0 && dir != last_dir) ++d.reversals;
      last_dir = dir;
      count += dir;
      d.ticks.push_back(i);
      d.counts.push_back(count);
    }
    prev = now;
  }
  return d;
}

std::vector<CrossingEvent> read_all(SigrokSource& src) {
  std::vector<CrossingEvent> all;
  EventBlock b;
  while (src.read(b)) all.insert(all.end(), b.events.begin(), b.events.end());
  return all;
}

}  // namespace

TEST(LogicEdges, EqualBruteForceForEveryUnitSizeAndAnySplit) {
  std::mt19937 rng(7);
  for (unsigned unit = 1; unit <= kMaxUnitSize; ++unit) {
    const std::size_t samples = 5000;
    std::vector<std::uint8_t> data(samples * unit);
    // Mostly quiet, as a gyro's comparators are: each bit flips with probability 1/50.
    std::vector<std::uint8_t> level(unit, 0);
    for (std::size_t i = 0; i < samples; ++i) {
      for (unsigned b = 0; b < unit; ++b) {
        for (unsigned k = 0; k < 8; ++k) {
          if (rng() % 50 == 0) level[b] ^= static_cast<std::uint8_t>(1U << k);
        }
        data[i * unit + b] = level[b];
      }
    }
    const std::vector<unsigned> channels = {0, 3, unit * 8 - 1};
    std::vector<CrossingEvent> expect;
    for (std::size_t i = 1; i < samples; ++i) {
      for (const unsigned c : channels) {
        const int before = (data[(i - 1) * unit + c / 8] >> (c % 8)) & 1;
        const int now = (data[i * unit + c / 8] >> (c % 8)) & 1;
        if (before != now) expect.push_back(CrossingEvent{i, static_cast<ChannelId>(c), now ? Edge::rising : Edge::falling});
      }
    }
    std::sort(expect.begin(), expect.end(), [](const CrossingEvent& x, const CrossingEvent& y) {
      return x.tick != y.tick ? x.tick < y.tick : x.channel < y.channel;
    });
    for (const std::size_t split : {data.size(), std::size_t{1}, std::size_t{7}, std::size_t{4093}}) {
      LogicEdgeExtractor x(channels, unit);
      std::vector<CrossingEvent> got;
      for (std::size_t at = 0; at < data.size(); at += split) {
        x.feed(std::span<const std::uint8_t>(data).subspan(at, std::min(split, data.size() - at)), got);
      }
      EXPECT_EQ(got, expect) << "unit " << unit << ", split " << split;
      EXPECT_EQ(x.samples(), samples);
    }
  }
  EXPECT_THROW(LogicEdgeExtractor({8}, 1), std::invalid_argument);
  EXPECT_THROW(LogicEdgeExtractor({0}, 9), std::invalid_argument);
}

TEST(SigrokMetadata, SampleratesAsSigrokWritesThem) {
  EXPECT_EQ(parse_samplerate("1 MHz"), 1e6);
  EXPECT_EQ(parse_samplerate("1MHz"), 1e6);
  EXPECT_EQ(parse_samplerate("12.500000 MHz"), 12.5e6);
  EXPECT_EQ(parse_samplerate("24000000"), 24e6);
  EXPECT_EQ(parse_samplerate("250 kHz"), 250e3);
  EXPECT_EQ(parse_samplerate("24M"), 24e6);
  EXPECT_EQ(parse_samplerate("1 GHz"), 1e9);
  for (const char* bad : {"", "fast", "MHz", "-1 MHz", "0", "1 MHzz", "nan"}) {
    EXPECT_THROW(parse_samplerate(bad), SigrokError) << bad;
  }
}

// Every way a file can be wrong is one line that names the problem.
TEST(SigrokFile, BadInputIsOneSentenceNamingTheProblem) {
  const std::string ok_meta =
      "[global]\nsigrok version=0.5.2\n\n[device 1]\ncapturefile=logic-1\ntotal probes=2\nsamplerate=1 MHz\n"
      "unitsize=1\nprobe1=A\nprobe2=B\n";
  const std::string data(1000, '\0');
  struct Case {
    std::string name;
    std::vector<std::pair<std::string, std::string>> members;
    std::string map;
    std::string expect;
  };
  auto meta_with = [&](const std::string& from, const std::string& to) {
    std::string m = ok_meta;
    m.replace(m.find(from), from.size(), to);
    return m;
  };
  const std::vector<Case> cases = {
      {"no_metadata.sr", {{"version", "2"}, {"logic-1-1", data}}, "", "a zip without 'metadata'"},
      {"no_samplerate.sr", {{"version", "2"}, {"metadata", meta_with("samplerate=1 MHz\n", "")}, {"logic-1-1", data}}, "", "has no samplerate"},
      {"odd_samplerate.sr", {{"version", "2"}, {"metadata", meta_with("1 MHz", "one megahertz")}, {"logic-1-1", data}}, "", "samplerate 'one megahertz' is not a rate"},
      {"wide_unit.sr", {{"version", "2"}, {"metadata", meta_with("unitsize=1", "unitsize=4")}, {"logic-1-1", data}}, "", "unitsize 4 bytes is larger than 2 channel(s) need"},
      {"narrow_unit.sr", {{"version", "2"}, {"metadata", meta_with("total probes=2", "total probes=12")}, {"logic-1-1", data}}, "", "12 channels do not fit a unitsize of 1"},
      {"unknown_channel.sr", {{"version", "2"}, {"metadata", ok_meta}, {"logic-1-1", data}}, "XA:A,B:B", "channel 'XA' is not in"},
      {"no_data.sr", {{"version", "2"}, {"metadata", ok_meta}}, "", "no logic data"},
      {"version_9.sr", {{"version", "9"}, {"metadata", ok_meta}, {"logic-1-1", data}}, "", "version '9'"},
  };
  for (const Case& c : cases) {
    const std::string path = temp_path(c.name);
    write_zip(path, c.members);
    SigrokSourceOptions o;
    o.file = path;
    o.map = c.map;
    try {
      SigrokSource src(o);
      ADD_FAILURE() << c.name << " opened";
    } catch (const SigrokError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.expect), std::string::npos) << c.name << ": " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  const std::string not_zip = temp_path("not_a_zip.sr");
  std::ofstream(not_zip) << "just text, not a zip";
  SigrokSourceOptions o;
  o.file = not_zip;
  try {
    SigrokSource src(o);
    ADD_FAILURE() << "a text file opened";
  } catch (const SigrokError& e) {
    EXPECT_NE(std::string(e.what()).find("not a zip archive"), std::string::npos) << e.what();
  }
}

// sigrok-dumps' optical mouse sensor (ADNS-2051, XA/XB in quadrature, 1 MHz, a v1 file):
// rlgc's source + decoder agree with the independent decoder at every edge.
TEST(SigrokFile, RealMouseCapturesDecodeAsTheIndependentDecoderDoes) {
  for (const std::string name : {"avago_adns_2051_move_mouse_left_right.sr", "avago_adns_2051_move_mouse_fast.sr"}) {
    const std::string path = kData + name;
    const std::vector<std::uint8_t> raw = raw_logic(path);
    const Decoded ref = decode_raw(raw, 1, 2);  // probe2 = XA (bit 1), probe3 = XB (bit 2)
    ASSERT_GT(ref.counts.size(), 100U) << name;
    EXPECT_EQ(ref.errors, 0U) << name;

    SigrokSourceOptions o;
    o.file = path;
    o.map = "XA:A,XB:B";
    SigrokSource src(o);
    EXPECT_EQ(src.info().clock.rate_hz, 1e6);
    const std::vector<CrossingEvent> events = read_all(src);
    EXPECT_EQ(src.samples(), raw.size()) << name;
    EXPECT_EQ(src.lost_samples(), 0U);
    ASSERT_EQ(events.size(), ref.ticks.size()) << name;
    QuadratureDecoder dec;
    std::vector<std::int64_t> levels;
    std::size_t first_synced = events.size();
    for (std::size_t i = 0; i < events.size(); ++i) {
      EXPECT_EQ(events[i].tick, ref.ticks[i]) << name << " edge " << i;
      const auto route = src.info().channels.route(events[i].channel);
      ASSERT_TRUE(route);
      const DecodedEdge d = dec.feed(route->role, events[i].edge);
      if (d.status == DecodeStatus::ok) {
        if (first_synced == events.size()) first_synced = i;
        // An edge's level is the boundary it crossed; the state it left us in is one less
        // when moving down.
        levels.push_back(d.direction > 0 ? d.level : d.level - 1);
      }
    }
    // Same count at every edge once rlgc's decoder knows both levels (up to its origin and sense).
    ASSERT_LT(first_synced, 3U);
    const std::int64_t sign = (levels[1] - levels[0]) * (ref.counts[first_synced + 1] - ref.counts[first_synced]);
    ASSERT_NE(sign, 0);
    const std::int64_t s = sign > 0 ? 1 : -1;
    for (std::size_t k = 0; k < levels.size(); ++k) {
      ASSERT_EQ(s * (levels[k] - levels[0]), ref.counts[first_synced + k] - ref.counts[first_synced]) << name << " edge " << k;
    }
    EXPECT_EQ(s * (levels.back() - levels[0]), ref.counts.back() - ref.counts[first_synced]) << "final count";
    EXPECT_EQ(dec.reversals(), ref.reversals) << name;
    EXPECT_EQ(dec.lost_edges(), 0U);
  }
}

// sigrok's synthetic rotary encoder (v2) against sigrok's own Gray-code decoder output
// (sigrok-test decoder/test/graycode/rotary_sin.output): the count at every edge.
TEST(SigrokFile, RotaryEncoderMatchesSigroksGrayCodeDecoder) {
  std::ifstream in(kData + "rotary_sin.output");
  ASSERT_TRUE(in);
  // Lines "START-END graycode: count: \"N\"" (std::regex is avoided: GCC 12 warns falsely
  // inside it under the sanitizer build).
  std::vector<std::pair<std::uint64_t, std::int64_t>> ref;  // (sample of the edge, count after it)
  std::string line;
  const std::string key = " graycode: count: \"";
  while (std::getline(in, line)) {
    const std::size_t at = line.find(key);
    if (at == std::string::npos) continue;
    ref.emplace_back(std::stoull(line.substr(0, line.find('-'))), std::stoll(line.substr(at + key.size())));
  }
  ASSERT_EQ(ref.size(), 1016U);
  ASSERT_EQ(ref.front().first, 0U);  // the decoder's first segment starts at the capture
  SigrokSourceOptions o;
  o.file = kData + "rotary-sin.sr";
  o.map = "0:A,1:B";
  SigrokSource src(o);
  const std::vector<CrossingEvent> events = read_all(src);
  // Every segment after the first starts at an edge, and the last edge opens one more.
  ASSERT_EQ(events.size(), ref.size());
  QuadratureDecoder dec;
  std::optional<std::pair<std::int64_t, std::int64_t>> origin;  // (our level, their count) at the first synced edge
  int sense = 0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const DecodedEdge d = dec.feed(src.info().channels.route(events[i].channel)->role, events[i].edge);
    if (i + 1 == ref.size()) break;  // the last edge: its segment is still open in the reference
    EXPECT_EQ(events[i].tick, ref[i + 1].first) << i;
    if (d.status != DecodeStatus::ok) continue;
    const std::int64_t state = d.direction > 0 ? d.level : d.level - 1;
    if (!origin) {
      origin = {state, ref[i + 1].second};
      continue;
    }
    if (sense == 0) sense = (state - origin->first) * (ref[i + 1].second - origin->second) > 0 ? 1 : -1;
    ASSERT_EQ(sense * (state - origin->first), ref[i + 1].second - origin->second) << "edge " << i;
    ++compared;
  }
  EXPECT_GT(compared, 1000U);
  EXPECT_EQ(dec.reversals(), 4U);  // sigrok's decoder: increment +1, -1, +1, -1 after the first
}

// A chunked v2 capture (10 chunks, 2 MHz, 4 of 8 channels enabled): every sample arrives, in
// order, and the edges of a channel equal the raw count.
TEST(SigrokFile, AChunkedCaptureArrivesWhole) {
  const std::string path = kData + "grbl_cnc_1.sr";
  const SrFileContents c = inspect_sr_file(path);
  EXPECT_EQ(c.version, 2);
  EXPECT_EQ(c.chunks.size(), 10U);
  EXPECT_EQ(c.metadata.samplerate_hz, 2e6);
  const std::vector<std::uint8_t> raw = raw_logic(path);
  EXPECT_EQ(c.samples, raw.size());
  std::uint64_t step_edges = 0, en_edges = 0;
  for (std::size_t i = 1; i < raw.size(); ++i) {
    step_edges += ((raw[i] ^ raw[i - 1]) >> 1) & 1U;
    en_edges += (raw[i] ^ raw[i - 1]) & 1U;
  }
  SigrokSourceOptions o;
  o.file = path;
  o.map = "1:A,0:B";
  SigrokSource src(o);
  std::uint64_t a = 0, b = 0;
  Tick last = 0;
  EventBlock block;
  while (src.read(block)) {
    EXPECT_TRUE(block.gaps.empty());
    for (const CrossingEvent& e : block.events) {
      EXPECT_GE(e.tick, last);
      last = e.tick;
      (e.channel == 1 ? a : b) += 1;
    }
  }
  EXPECT_EQ(src.samples(), raw.size());
  EXPECT_EQ(a, step_edges);
  EXPECT_EQ(b, en_edges);
  EXPECT_GT(step_edges, 1000U);
}

// A v2 file with a chunk missing: libsigrok stops at the hole; the rest becomes a marked gap
// and a note, never a silent jump.
TEST(SigrokFile, AMissingChunkIsAMarkedGap) {
  const std::string meta =
      "[global]\nsigrok version=0.5.2\n\n[device 1]\ncapturefile=logic-1\ntotal probes=2\nsamplerate=1 MHz\n"
      "unitsize=1\nprobe1=A\nprobe2=B\n";
  std::string chunk;
  for (int i = 0; i < 4000; ++i) chunk.push_back(static_cast<char>(((i / 10) % 4 == 0) ? 0 : ((i / 10) % 4 == 1) ? 1 : ((i / 10) % 4 == 2) ? 3 : 2));
  const std::string path = temp_path("hole.sr");
  write_zip(path, {{"version", "2"}, {"metadata", meta}, {"logic-1-1", chunk}, {"logic-1-3", chunk}});
  SigrokSourceOptions o;
  o.file = path;
  SigrokSource src(o);
  std::vector<StreamGap> gaps;
  EventBlock b;
  Tick end = 0;
  while (src.read(b)) {
    gaps.insert(gaps.end(), b.gaps.begin(), b.gaps.end());
    end = b.complete_until_tick;
  }
  EXPECT_EQ(src.samples(), 4000U);
  ASSERT_EQ(gaps.size(), 1U);
  EXPECT_EQ(gaps[0].from_tick, 4000U);
  EXPECT_EQ(gaps[0].to_tick, 8000U);  // at least: how long the missing chunk was is unknown
  EXPECT_EQ(end, 8000U);
  EXPECT_EQ(src.lost_samples(), 4000U);
  ASSERT_EQ(src.notes().size(), 1U);
  EXPECT_NE(src.notes()[0].find("chunk logic-1-2 is missing"), std::string::npos) << src.notes()[0];
}

// libsigrok's demo device, live: a bounded acquisition of its Gray-code pattern, stop and
// restart, and a device that is not there.
TEST(SigrokLive, DemoDeviceDeliversItsPatternForTheTimeAskedAndRestarts) {
  for (int run = 0; run < 2; ++run) {
    SigrokSourceOptions o;
    o.live = parse_sigrok_device("demo:logic_channels=4:pattern=graycode");
    o.live.samplerate_hz = 200e3;
    o.live.duration_s = 0.25;
    o.map = "D0:A,D1:B";
    SigrokSource src(o);
    EXPECT_TRUE(src.live());
    EXPECT_EQ(src.samplerate_hz(), 200e3);
    const std::vector<CrossingEvent> events = read_all(src);
    EXPECT_EQ(src.samples(), 50000U) << "run " << run;
    // The demo's Gray code: D0 and D1 never change in the same sample, edges alternate in
    // polarity per channel, and they come at the pattern's fixed spacing.
    std::map<ChannelId, std::vector<CrossingEvent>> by_channel;
    for (const CrossingEvent& e : events) by_channel[e.channel].push_back(e);
    ASSERT_EQ(by_channel.size(), 2U);
    for (const auto& [ch, list] : by_channel) {
      ASSERT_GT(list.size(), 100U);
      for (std::size_t i = 1; i < list.size(); ++i) EXPECT_NE(list[i].edge, list[i - 1].edge) << "channel " << ch;
      std::map<Tick, int> spacing;
      for (std::size_t i = 1; i < list.size(); ++i) ++spacing[list[i].tick - list[i - 1].tick];
      EXPECT_LE(spacing.size(), 2U) << "channel " << ch;  // a fixed period (the pattern wraps at most once)
    }
    for (std::size_t i = 1; i < events.size(); ++i) EXPECT_FALSE(events[i].tick == events[i - 1].tick) << i;
  }
  // Stop mid-acquisition: read ends soon with what was acquired.
  {
    SigrokSourceOptions o;
    o.live = parse_sigrok_device("demo:pattern=graycode");
    o.live.samplerate_hz = 100e3;
    o.map = "D0:A,D1:B";
    SigrokSource src(o);
    EventBlock b;
    ASSERT_TRUE(src.read(b));
    EXPECT_TRUE(src.request_stop());
    int blocks = 0;
    while (src.read(b) && blocks < 100000) ++blocks;
    EXPECT_LT(blocks, 100000);
  }
  // A device that stops delivering before the end asked for (here the demo's own time limit
  // ends it after 0.1 s of the 1 s asked for; an unplugged analyzer looks the same): the
  // samples it did deliver arrive, then one sentence saying how far it got.
  {
    SigrokSourceOptions o;
    o.live = parse_sigrok_device("demo:pattern=graycode:limit_time=100");
    o.live.samplerate_hz = 100e3;
    o.live.duration_s = 1.0;
    o.map = "D0:A,D1:B";
    SigrokSource src(o);
    EventBlock b;
    std::uint64_t events = 0;
    try {
      while (src.read(b)) events += b.events.size();
      ADD_FAILURE() << "the early stop went unnoticed";
    } catch (const SigrokError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("stopped after"), std::string::npos) << what;
      EXPECT_NE(what.find("of the 100000 samples asked for"), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_GT(events, 100U);
    EXPECT_LT(src.samples(), 100000U);
  }
  SigrokSourceOptions none;
  none.live = parse_sigrok_device("fx2lafw");
  none.map = "0:A,1:B";
  try {
    SigrokSource src(none);
    ADD_FAILURE() << "an fx2lafw appeared";
  } catch (const SigrokError& e) {
    EXPECT_NE(std::string(e.what()).find("no device found"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_sigrok_device("demo:pattern"), SigrokError);
  SigrokSourceOptions bad;
  bad.live = parse_sigrok_device("nosuchdriver");
  EXPECT_THROW(SigrokSource{bad}, SigrokError);
}
