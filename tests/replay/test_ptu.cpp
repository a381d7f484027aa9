// SPDX-License-Identifier: GPL-3.0-or-later
// PicoQuant PTU import: files laid out as PicoQuant documents them (tag header, T2 records
// with overflows), made here from a virtual gyro session, must give back its events.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/replay/ptu_source.hpp"

using namespace rlgc;

namespace {

constexpr std::uint32_t kTyEmpty8 = 0xFFFF0008;
constexpr std::uint32_t kTyInt8 = 0x10000008;
constexpr std::uint32_t kTyFloat8 = 0x20000008;
constexpr std::uint32_t kTyAnsiString = 0x4001FFFF;

struct PtuWriter {
  std::ofstream out;
  explicit PtuWriter(const std::string& path) : out(path, std::ios::binary | std::ios::trunc) {
    out.write("PQTTTR\0\0", 8);
    out.write("1.0.00\0\0", 8);
  }
  void tag(const char* id, std::uint32_t type, const void* value8, const std::string& data = {}) {
    char ident[32] = {};
    std::strncpy(ident, id, sizeof ident - 1);
    const std::int32_t idx = -1;
    out.write(ident, 32);
    out.write(reinterpret_cast<const char*>(&idx), 4);
    out.write(reinterpret_cast<const char*>(&type), 4);
    out.write(static_cast<const char*>(value8), 8);
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
  }
  void header(std::uint32_t rec_type, double resolution_s, std::int64_t records) {
    const std::string comment = "rlgc test file";
    const std::string padded = comment + std::string(8 - comment.size() % 8, '\0');
    const std::int64_t len = static_cast<std::int64_t>(padded.size());
    tag("File_Comment", kTyAnsiString, &len, padded);
    const std::int64_t type = rec_type;
    tag("TTResultFormat_TTTRRecType", kTyInt8, &type);
    tag("TTResult_NumberOfRecords", kTyInt8, &records);
    tag("MeasDesc_GlobalResolution", kTyFloat8, &resolution_s);
    const std::int64_t zero = 0;
    tag("Header_End", kTyEmpty8, &zero);
  }
  void record(std::uint32_t r) { out.write(reinterpret_cast<const char*>(&r), 4); }
};

struct Session {
  std::vector<CrossingEvent> events;
};

Session session() {
  sim::VirtualCardConfig c;
  c.duration_s = 0.3;
  sim::VirtualCard card(c);
  Session s;
  EventBlock b;
  while (card.read(b)) s.events.insert(s.events.end(), b.events.begin(), b.events.end());
  return s;
}

/// Input number for each (channel, edge) of the virtual card: A+ A- B+ B- P+ P-.
int input_for(const CrossingEvent& e) { return 2 * e.channel + (e.edge == Edge::rising ? 0 : 1); }

const char* kMap = "0:A+,1:A-,2:B+,3:B-,4:P+,5:P-";
const char* kHydraMap = "1:A+,2:A-,3:B+,4:B-,5:P+,6:P-";

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rlgc_test_ptu_" + std::to_string(::getpid()) + name)).string();
}

std::vector<CrossingEvent> read_all(rec::PtuSource& src) {
  std::vector<CrossingEvent> out;
  EventBlock b;
  while (src.read(b)) out.insert(out.end(), b.events.begin(), b.events.end());
  return out;
}

/// Writes events (10 ns ticks) as a HydraHarp V2 T2 file at 1 ps, one overflow record per
/// run of overflows (V2 carries the count), input = 2·channel + (falling ? 1 : 0) + 1.
void write_hydraharp_v2(const std::string& path, const std::vector<CrossingEvent>& events,
                        std::vector<std::uint32_t> extra_records = {}) {
  constexpr std::uint64_t kUnitsPerTick = 10000;
  constexpr std::uint64_t kWrap = 33554432;
  std::vector<std::uint32_t> recs;
  std::uint64_t base = 0;
  for (const auto& e : events) {
    const std::uint64_t t = e.tick * kUnitsPerTick;
    if (t >= base + kWrap) {
      const std::uint64_t n = (t - base) / kWrap;
      recs.push_back(0xFE000000U | static_cast<std::uint32_t>(n));
      base += n * kWrap;
    }
    const auto channel = static_cast<std::uint32_t>(input_for(e));  // field = input − 1
    recs.push_back((channel << 25U) | static_cast<std::uint32_t>(t - base));
  }
  recs.insert(recs.end(), extra_records.begin(), extra_records.end());
  PtuWriter w(path);
  w.header(0x01010204, 1e-12, static_cast<std::int64_t>(recs.size()));
  for (const auto r : recs) w.record(r);
}

}  // namespace

TEST(Ptu, PicoHarpT2WithOverflowsImportsExactly) {
  const Session s = session();
  const std::string path = temp_path("picoharp.ptu");
  constexpr std::uint64_t kUnitsPerTick = 2500;  // 10 ns ticks in 4 ps units
  constexpr std::uint64_t kWrap = 210698240;
  {
    std::vector<std::uint32_t> recs;
    std::uint64_t base = 0;
    for (const auto& e : s.events) {
      const std::uint64_t t = e.tick * kUnitsPerTick;
      while (t >= base + kWrap) {
        recs.push_back(0xF0000000U);  // overflow: channel 15, low nibble 0
        base += kWrap;
      }
      recs.push_back((static_cast<std::uint32_t>(input_for(e)) << 28U) | static_cast<std::uint32_t>(t - base));
    }
    recs.push_back(0xF0000003U);  // a marker record: ignored
    PtuWriter w(path);
    w.header(0x00010203, 4e-12, static_cast<std::int64_t>(recs.size()));
    for (const auto r : recs) w.record(r);
  }
  rec::PtuSource src(path, rec::parse_ptu_map(kMap));
  EXPECT_EQ(src.header().format_name, "PicoHarp T2");
  EXPECT_NEAR(src.info().clock.rate_hz, 250e9, 1.0);
  const auto got = read_all(src);
  ASSERT_EQ(got.size(), s.events.size());
  EXPECT_GT(src.overflows(), 300U);  // 0.3 s / 0.84 ms
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].tick, s.events[i].tick * kUnitsPerTick) << i;
    ASSERT_EQ(got[i].channel, s.events[i].channel) << i;
    ASSERT_EQ(got[i].edge, s.events[i].edge) << i;
  }
  std::filesystem::remove(path);
}

TEST(Ptu, HydraHarpV2T2WithMultipleOverflowsImportsExactly) {
  const Session s = session();
  const std::string path = temp_path("hydraharp.ptu");
  constexpr std::uint64_t kUnitsPerTick = 10000;  // 1 ps units
  write_hydraharp_v2(path, s.events, {0x80000000U | 12345U});  // + a sync record (input 0)
  rec::PtuSource src(path, rec::parse_ptu_map(kHydraMap));
  EXPECT_EQ(src.header().format_name, "HydraHarp V2 T2");
  const auto got = read_all(src);
  ASSERT_EQ(got.size(), s.events.size());
  EXPECT_EQ(src.unmapped_records(), 1U);
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].tick, s.events[i].tick * kUnitsPerTick) << i;
    ASSERT_EQ(got[i].channel, s.events[i].channel) << i;
    ASSERT_EQ(got[i].edge, s.events[i].edge) << i;
  }
  std::filesystem::remove(path);
}

TEST(Ptu, BothEdgeInputsAlternate) {
  const std::string path = temp_path("both.ptu");
  {
    PtuWriter w(path);
    w.header(0x01010204, 1e-12, 4);
    for (std::uint32_t t = 1; t <= 4; ++t) w.record((0U << 25U) | t * 1000);  // input 1
  }
  rec::PtuSource src(path, rec::parse_ptu_map("1:A"));
  const auto got = read_all(src);
  ASSERT_EQ(got.size(), 4U);
  EXPECT_EQ(got[0].edge, Edge::rising);
  EXPECT_EQ(got[1].edge, Edge::falling);
  EXPECT_EQ(got[2].edge, Edge::rising);
  std::filesystem::remove(path);
}

TEST(Ptu, UnsupportedAndBrokenFilesSaySoClearly) {
  const std::string t3 = temp_path("t3.ptu");
  {
    PtuWriter w(t3);
    w.header(0x00010303, 4e-12, 0);  // PicoHarp T3
  }
  try {
    rec::PtuSource src(t3, rec::parse_ptu_map(kMap));
    ADD_FAILURE();
  } catch (const rec::PtuError& e) {
    EXPECT_NE(std::string(e.what()).find("PicoHarp T3 is not supported"), std::string::npos) << e.what();
  }
  const std::string junk = temp_path("junk.ptu");
  std::ofstream(junk) << "not a ptu file at all";
  EXPECT_THROW(rec::PtuSource(junk, rec::parse_ptu_map(kMap)), rec::PtuError);
  const std::string cut = temp_path("cut.ptu");
  {
    std::ofstream out(cut, std::ios::binary);
    out.write("PQTTTR\0\0" "1.0.00\0\0", 16);
    out.write("TTResultFor", 11);  // a tag cut in half
  }
  try {
    rec::PtuSource src(cut, rec::parse_ptu_map(kMap));
    ADD_FAILURE();
  } catch (const rec::PtuError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  for (const char* bad : {"", "1", "1:C+", "x:A+", "1:A*", "1:A+,1:B+", "1:99.A"}) {
    EXPECT_THROW(rec::parse_ptu_map(bad), rec::PtuError) << bad;
  }
  for (const auto& p : {t3, junk, cut}) std::filesystem::remove(p);
}

TEST(Ptu, ImportAndReplayFromTheCommandLine) {
  sim::VirtualCardConfig c;
  c.duration_s = 3.0;
  sim::VirtualCard card(c);
  const std::string ptu = temp_path("cli.ptu");
  std::vector<CrossingEvent> events;
  EventBlock b;
  while (card.read(b)) events.insert(events.end(), b.events.begin(), b.events.end());
  write_hydraharp_v2(ptu, events);
  const std::string rlg = temp_path("cli.rlg");
  const std::string bin = RLGC_BINARY;
  auto sh = [](const std::string& cmd) { return std::system((cmd + " > /dev/null 2>&1").c_str()); };
  EXPECT_EQ(sh(bin + " import " + ptu + " --map " + kHydraMap + " --output " + rlg), 0);
  EXPECT_EQ(sh(bin + " info " + rlg), 0);
  const std::string json = temp_path("cli.json");
  EXPECT_EQ(sh(bin + " replay " + ptu + " --map " + kHydraMap + " --json " + json), 0);
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  // No truth in a tagger file: the Allan-based figures say whether compensation works.
  EXPECT_FALSE(j.contains("rw_true_compensated_deg_rth"));
  EXPECT_LT(j["arw_allan_compensated_deg_rth"].get<double>(), 0.2 * j["arw_allan_uncompensated_deg_rth"].get<double>());
  EXPECT_NEAR(j["lockin_estimated_dps"].get<double>(), 0.05, 0.005);
  // Without --map, and with a T3 file: one clear error each.
  EXPECT_EQ(WEXITSTATUS(sh(bin + " replay " + ptu)), 2);
  // The simulated gyro's replay has no word about a broken sequence; the real HydraHarp file's
  // photon stream on one input, mapped as a gyro's A, does (every other event a lost edge).
  auto said_by = [](const std::string& cmd) {
    const std::string out = temp_path("said.txt");
    std::system((cmd + " > " + out + " 2>&1").c_str());
    std::ifstream f(out);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  const std::string quadrature = "do not follow an A/B quadrature sequence";
  EXPECT_EQ(said_by(bin + " replay " + ptu + " --map " + kHydraMap).find(quadrature), std::string::npos);
  const std::string photons = said_by(bin + " replay " RLGC_TEST_DATA "/ptu/libpicoquant_v30_t2.ptu --map 1:A+ --no-edge-fit-cache");
  EXPECT_NE(photons.find(quadrature), std::string::npos) << photons;
  EXPECT_NE(photons.find("no turnaround in"), std::string::npos) << photons;
  // The summary carries them for scripts; a healthy replay has none.
  EXPECT_FALSE(j.contains("warnings"));
  const std::string photons_json = temp_path("photons.json");
  sh(bin + " replay " RLGC_TEST_DATA "/ptu/libpicoquant_v30_t2.ptu --map 1:A+ --no-edge-fit-cache --json " + photons_json);
  std::ifstream pin(photons_json);
  const auto pj = nlohmann::json::parse(pin);
  ASSERT_TRUE(pj.contains("warnings"));
  EXPECT_EQ(pj["warnings"].size(), 2U);
  // Calibration reads PTU files through the same path (3 s are too little for it, and it says so).
  const std::string calib_out = temp_path("calib.txt");
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " calibrate " + ptu + " --map " + kHydraMap + " --output /tmp > " + calib_out +
                                     " 2>&1").c_str())),
            2);
  std::ifstream cin(calib_out);
  const std::string said((std::istreambuf_iterator<char>(cin)), std::istreambuf_iterator<char>());
  EXPECT_NE(said.find(ptu + ": 3.0 s of data"), std::string::npos) << said;
  EXPECT_NE(said.find("calibration needs at least"), std::string::npos) << said;
  std::filesystem::remove(calib_out);
  for (const auto& p : {ptu, rlg, json}) std::filesystem::remove(p);
}

// A HydraHarp T2 file written by PicoQuant's own acquisition software (HydraHarp AcqUI 3.0,
// from libpicoquant's sample data): events per input, overflows and duration against the
// test's own reading of its records.
TEST(Ptu, AFileFromPicoQuantsOwnSoftwareReadsAsItsRecordsSay) {
  const std::string path = RLGC_TEST_DATA "/ptu/libpicoquant_v30_t2.ptu";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in);
  const rec::PtuHeader h = rec::read_ptu_header(in, path);
  EXPECT_EQ(h.format_name, "HydraHarp V2 T2");
  EXPECT_EQ(h.records, 435319U);  // TTResult_NumberOfRecords, as libpicoquant's dump says
  EXPECT_DOUBLE_EQ(h.resolution_s, 1e-12);
  EXPECT_EQ(std::filesystem::file_size(path), h.data_offset + 4 * h.records);
  // The records, read here: HydraHarp V2 T2 = special(1) channel(6) timetag(25).
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  std::map<int, std::uint64_t> per_input;
  std::uint64_t overflows = 0, overflow_records = 0, markers = 0, base = 0, last = 0;
  constexpr std::uint64_t kWrap = std::uint64_t{1} << 25;
  for (std::uint64_t i = 0; i < h.records; ++i) {
    std::uint32_t r = 0;
    in.read(reinterpret_cast<char*>(&r), 4);
    const std::uint32_t special = r >> 31, channel = (r >> 25) & 0x3F, tag = r & 0x1FFFFFF;
    if (special != 0 && channel == 0x3F) {
      const std::uint64_t n = tag == 0 ? 1 : tag;
      overflows += n;
      ++overflow_records;
      base += n * kWrap;
    } else if (special != 0 && channel != 0) {
      ++markers;
    } else {
      ++per_input[special != 0 ? 0 : static_cast<int>(channel) + 1];
      last = base + tag;
    }
  }
  ASSERT_FALSE(per_input.empty());
  // Every input with events mapped (both edges alternating), so rlgc must deliver them all.
  std::string map;
  const char* roles[] = {"A", "B", "P"};
  std::map<int, ChannelId> channel_of;
  int k = 0;
  for (const auto& [input, n] : per_input) map += (map.empty() ? "" : ",") + std::to_string(input) + ":" + roles[k++];
  if (per_input.size() == 1) map += ",63:B";  // a gyro needs a B; an input that never fires
  rec::PtuSource src(path, rec::parse_ptu_map(map));
  std::map<SignalRole, std::uint64_t> got;
  Tick end = 0;
  EventBlock b;
  while (src.read(b)) {
    for (const CrossingEvent& e : b.events) {
      ++got[src.info().channels.route(e.channel)->role];
      end = e.tick;
    }
  }
  k = 0;
  for (const auto& [input, n] : per_input) {
    EXPECT_EQ(got[static_cast<SignalRole>(k++)], n) << "input " << input;
  }
  EXPECT_EQ(src.overflows(), overflow_records);  // records; one V2 record can stand for many wraps
  EXPECT_GT(overflows, overflow_records);         // and here they do: the time still comes out right
  EXPECT_EQ(markers, 0U);
  EXPECT_EQ(end, last);
  // MeasDesc_AcquisitionTime = 5000 ms: the last event lies within it.
  EXPECT_GT(src.info().clock.seconds(end), 4.0);
  EXPECT_LE(src.info().clock.seconds(end), 5.0);
  std::printf("HydraHarp file: %zu input(s), %llu events, %llu overflow records (%llu wraps), last event at %.6f s\n",
              per_input.size(), static_cast<unsigned long long>(per_input.begin()->second),
              static_cast<unsigned long long>(overflow_records), static_cast<unsigned long long>(overflows),
              src.info().clock.seconds(end));
}
