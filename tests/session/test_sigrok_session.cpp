// SPDX-License-Identifier: GPL-3.0-or-later
// sigrok through the whole command line: a virtual-gyro session exported as a 24 MHz sigrok
// file and replayed gives the compensated figures of the same session on a 24 MHz virtual
// card; the export writes every event; info, import and bad input say what they should; a
// live demo device runs through `rlgc bench`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

const std::string kBin = RLGC_BINARY;
const std::string kData = RLGC_TEST_DATA "/sigrok/";

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("rlgc_test_sigrok_session_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

int sh(const std::string& cmd, const std::string& out = "/dev/null") {
  return WEXITSTATUS(std::system((cmd + " > " + out + " 2>&1").c_str()));
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

nlohmann::json json_of(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(SigrokSession, A24MHzExportReplaysToTheFiguresOfA24MHzCard) {
  // 100 MHz card recorded, written as a 24 MHz analyzer capture, replayed; against the same
  // virtual gyro (same seed, so the same noise) on a 24 MHz card.
  const std::string gyro = "--length 0.28 --lockin 0.05 --seed 5";
  const std::string rlg = temp_path("g.rlg"), sr = temp_path("g.sr"), events = temp_path("g.csv");
  ASSERT_EQ(sh(kBin + " record --source sim --duration 10 " + gyro + " --output " + rlg), 0);
  const std::string said = temp_path("export.txt");
  ASSERT_EQ(sh(kBin + " export " + rlg + " --sr " + sr + " --sr-rate 24M", said), 0) << slurp(said);
  const std::string replay = temp_path("sr.json"), card = temp_path("card.json");
  ASSERT_EQ(sh(kBin + " replay " + sr + " --length 0.28 --estimator model --json " + replay), 0);
  ASSERT_EQ(sh(kBin + " simulate --duration 10 --clock 24e6 --estimator model " + gyro + " --json " + card), 0);
  const nlohmann::json a = json_of(replay), b = json_of(card);
  // Every edge but those a 24 MHz sample merges (a handful at most) survives the round trip.
  EXPECT_NEAR(a["events"].get<double>(), b["events"].get<double>(), 10.0);
  EXPECT_EQ(a["turnarounds_detected"], b["turnarounds_detected"]);
  // The same noise: the uncompensated figure agrees closely. The compensated one at 1 s is
  // mostly the 24 MHz rounding's white angle noise (the walk the model leaves is ≈ 10× below
  // it), which the two round at different phases: they agree within 3 % of what
  // compensation removed (measured 9.5e-5 against 6.2e-5 deg/√h, uncompensated ≈ 3e-3).
  const double uncompensated = b["arw_at_1s_uncompensated_deg_rth"].get<double>();
  EXPECT_NEAR(a["arw_at_1s_uncompensated_deg_rth"].get<double>(), uncompensated, 0.03 * uncompensated);
  EXPECT_NEAR(a["arw_at_1s_compensated_deg_rth"].get<double>(), b["arw_at_1s_compensated_deg_rth"].get<double>(),
              0.03 * uncompensated);
  EXPECT_LT(a["arw_at_1s_compensated_deg_rth"].get<double>(), 0.2 * a["arw_at_1s_uncompensated_deg_rth"].get<double>());

  // The events CSV: one row per event of the recording, in tick order.
  const std::string short_rlg = temp_path("short.rlg");
  ASSERT_EQ(sh(kBin + " record --source sim --duration 2 " + gyro + " --output " + short_rlg), 0);
  ASSERT_EQ(sh(kBin + " export " + short_rlg + " --events " + events), 0);
  std::ifstream csv(events);
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "tick,time_s,channel,gyro,signal,edge");
  std::size_t rows = 0;
  unsigned long long last = 0;
  while (std::getline(csv, line)) {
    const unsigned long long tick = std::stoull(line.substr(0, line.find(',')));
    EXPECT_GE(tick, last);
    last = tick;
    ++rows;
  }
  const std::string rec_json = temp_path("rec.json");
  ASSERT_EQ(sh(kBin + " replay " + short_rlg + " --json " + rec_json), 0);
  EXPECT_EQ(rows, json_of(rec_json)["events"].get<std::size_t>());

  // info and import read the exported file; its channels name themselves (no --map needed).
  const std::string info = temp_path("info.txt");
  ASSERT_EQ(sh(kBin + " info " + sr, info), 0);
  EXPECT_NE(slurp(info).find("channels    3 of 3: 0.A (0), 0.B (1), 0.P (2)"), std::string::npos) << slurp(info);
  EXPECT_NE(slurp(info).find("samplerate  2.4e+07 Hz"), std::string::npos) << slurp(info);
  const std::string imported = temp_path("imported.rlg");
  ASSERT_EQ(sh(kBin + " import " + sr + " --output " + imported), 0);
  const std::string imported_json = temp_path("imported.json");
  ASSERT_EQ(sh(kBin + " replay " + imported + " --length 0.28 --estimator model --json " + imported_json), 0);
  EXPECT_EQ(json_of(imported_json)["events"], a["events"]);
  EXPECT_EQ(json_of(imported_json)["arw_at_1s_compensated_deg_rth"], a["arw_at_1s_compensated_deg_rth"]);
  for (const auto& p : {rlg, short_rlg, sr, events, replay, card, said, rec_json, info, imported, imported_json}) std::filesystem::remove(p);
}

// Three gyros with pick-offs are nine channels: a 2-byte sample. The file reads back with
// every event of every gyro.
TEST(SigrokSession, NineChannelsTakeTwoByteSamplesAndReadBack) {
  const std::string rlg = temp_path("three.rlg"), sr = temp_path("three.sr"), info = temp_path("three.txt");
  const std::string a = temp_path("three_rlg.csv"), b = temp_path("three_sr.csv");
  ASSERT_EQ(sh(kBin + " record --source sim --gyros 3 --duration 1 --seed 2 --output " + rlg), 0);
  ASSERT_EQ(sh(kBin + " export " + rlg + " --sr " + sr + " --sr-rate 100M"), 0);
  ASSERT_EQ(sh(kBin + " info " + sr, info), 0);
  EXPECT_NE(slurp(info).find("(2 byte(s) per sample)"), std::string::npos) << slurp(info);
  EXPECT_NE(slurp(info).find("channels    9 of 9"), std::string::npos) << slurp(info);
  // At the recording's own clock nothing moves: the events are the recording's, one for one.
  ASSERT_EQ(sh(kBin + " export " + rlg + " --events " + a), 0);
  ASSERT_EQ(sh(kBin + " export " + sr + " --events " + b), 0);
  // Rows as (tick, gyro, signal, edge): channel ids differ in numbering, and edges at one
  // tick come in channel order from the analyzer, so compare them sorted.
  auto rows_of = [](const std::string& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> out;
    while (std::getline(in, line)) {
      const std::size_t c1 = line.find(','), c2 = line.find(',', c1 + 1), c3 = line.find(',', c2 + 1);
      out.push_back(line.substr(0, c1) + line.substr(c3));
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const std::vector<std::string> ra = rows_of(a), rb = rows_of(b);
  EXPECT_GT(ra.size(), 1000000U);
  std::vector<std::string> only;
  std::set_symmetric_difference(ra.begin(), ra.end(), rb.begin(), rb.end(), std::back_inserter(only));
  // At most the first edge of each of the nine channels, whose level before it is unknown.
  EXPECT_LE(only.size(), 9U) << "of " << ra.size() << (only.empty() ? "" : ", e.g. " + only.front());
  for (const auto& p : {rlg, sr, info, a, b}) std::filesystem::remove(p);
}

TEST(SigrokSession, RealCapturesAndBadInputFromTheCommandLine) {
  const std::string out = temp_path("out.txt");
  // A real capture replays with a map by channel name.
  EXPECT_EQ(sh(kBin + " replay " + kData + "rotary-sin.sr --map 0:A,1:B --no-edge-fit-cache", out), 0) << slurp(out);
  EXPECT_NE(slurp(out).find("1016 events, 0 gaps"), std::string::npos) << slurp(out);
  // Its channels do not name roles: the map is asked for, naming the channels there are.
  EXPECT_EQ(sh(kBin + " replay " + kData + "avago_adns_2051_move_mouse_fast.sr", out), 2);
  EXPECT_NE(slurp(out).find("a channel map is needed"), std::string::npos) << slurp(out);
  EXPECT_NE(slurp(out).find("XA (1)"), std::string::npos) << slurp(out);
  EXPECT_EQ(sh(kBin + " replay " + kData + "avago_adns_2051_move_mouse_fast.sr --map XQ:A,XB:B", out), 2);
  EXPECT_NE(slurp(out).find("channel 'XQ' is not in"), std::string::npos) << slurp(out);
  EXPECT_EQ(sh(kBin + " info " + kData + "grbl_cnc_1.sr", out), 0);
  EXPECT_NE(slurp(out).find("in 10 chunk(s)"), std::string::npos) << slurp(out);
  EXPECT_EQ(sh(kBin + " bench --source sigrok: --duration 1", out), 2);
  EXPECT_NE(slurp(out).find("needs a driver"), std::string::npos) << slurp(out);
  std::filesystem::remove(out);
}

TEST(SigrokSession, TheDemoDeviceRunsLiveThroughBenchAndRecord) {
  const std::string json = temp_path("demo.json"), out = temp_path("demo.txt");
  ASSERT_EQ(sh(kBin + " bench --source sigrok:demo:pattern=graycode --samplerate 200k --map D0:A,D1:B --duration 0.5 "
                      "--no-record --json " + json,
               out),
            0)
      << slurp(out);
  const nlohmann::json j = json_of(json);
  EXPECT_GT(j["events"].get<double>(), 1000.0) << j.dump();
  EXPECT_EQ(j["gaps"], 0);
  // record takes the same source and flags, and the recording says where it came from.
  const std::string rlg = temp_path("demo.rlg");
  ASSERT_EQ(sh(kBin + " record --source sigrok:demo:pattern=graycode --samplerate 100k --map D0:A,D1:B --duration 0.3 "
                      "--output " + rlg,
               out),
            0)
      << slurp(out);
  ASSERT_EQ(sh(kBin + " info " + rlg, out), 0);
  EXPECT_NE(slurp(out).find("source      sigrok (sigrok:demo)"), std::string::npos) << slurp(out);
  EXPECT_NE(slurp(out).find("clock       100000 Hz"), std::string::npos) << slurp(out);
  for (const auto& p : {json, out, rlg}) std::filesystem::remove(p);
}
