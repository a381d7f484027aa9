// SPDX-License-Identifier: GPL-3.0-or-later
// The rlgc command as a user meets it: exit codes, one-line errors naming the flag, JSON.
#include <gtest/gtest.h>
#include "support/command_run.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <set>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

using Result = rlgc::test::CommandRun;

Result run(const std::string& args) {
  return rlgc::test::run_command(std::string(RLGC_BINARY) + " " + args);
}

std::string fmt_events(std::uint64_t n) { return "events        " + std::to_string(n) + " in"; }

int lines(const std::string& s) {
  int n = 0;
  for (const char c : s) n += c == '\n';
  return n;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("rlgc_test_cli_" + name);
}

}  // namespace

class BadSimulateInput : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(BadSimulateInput, OneLineErrorNamingTheFlag) {
  const auto& [args, flag] = GetParam();
  const Result r = run("simulate --duration 0.01 " + args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find(flag), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadSimulateInput,
    ::testing::Values(std::pair{std::string("--length -0.28"), std::string("--length")},
                      std::pair{std::string("--length 0"), std::string("--length")},
                      std::pair{std::string("--clock 0"), std::string("--clock")},
                      std::pair{std::string("--clock -1e6"), std::string("--clock")},
                      std::pair{std::string("--duration 0"), std::string("--duration")},
                      std::pair{std::string("--duration -5"), std::string("--duration")},
                      std::pair{std::string("--shape hexagon"), std::string("--shape")},
                      std::pair{std::string("--dither-amp 0.01"), std::string("--dither-amp")},
                      std::pair{std::string("--channels triple"), std::string("--channels")},
                      std::pair{std::string("--length abc"), std::string("--length")},
                      std::pair{std::string("--json /nonexistent-dir/out.json"), std::string("--json")},
                      std::pair{std::string("--no-such-flag 1"), std::string("--no-such-flag")},
                      std::pair{std::string("--estimator magic"), std::string("--estimator")},
                      std::pair{std::string("--fit 4"), std::string("--fit")},
                      std::pair{std::string("--skip -1"), std::string("--skip")},
                      std::pair{std::string("--paper-points 2"), std::string("--paper-points")},
                      std::pair{std::string("--forgetting 1.5"), std::string("--forgetting")},
                      std::pair{std::string("--dither-noise 0.5"), std::string("--dither-noise")},
                      std::pair{std::string("--pickoff-fit -1"), std::string("--pickoff-fit")},
                      std::pair{std::string("--pickoff-fit 65"), std::string("--pickoff-fit")},
                      std::pair{std::string("--threads 300"), std::string("--threads")}));

TEST(Cli, SimulateWritesTheSummaryJson) {
  const auto path = temp_file("simulate.json");
  std::filesystem::remove(path);
  const Result r = run("simulate --length 0.28 --lockin 0.05 --clock 100e6 --duration 1 --seed 1 --json " +
                       path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"events", "turnarounds", "duration_s", "k_fringes_per_rad", "rw_theory_deg_rth",
                          "rw_true_deg_rth", "turnaround_error_rms_rad", "fresnel_rms_rel", "estimator",
                          "rw_true_uncompensated_deg_rth", "rw_true_compensated_deg_rth", "rw_ratio",
                          "arw_allan_uncompensated_deg_rth", "arw_allan_compensated_deg_rth", "step_corr",
                          "lockin_estimated_dps", "beta_estimated_rad", "alignment_time_uncompensated_s",
                          "alignment_time_compensated_s"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["estimator"].get<std::string>(), "model");  // the default
  EXPECT_GT(j["rw_ratio"].get<double>(), 5.0);
  EXPECT_LT(j["alignment_time_compensated_s"].get<double>(), j["alignment_time_uncompensated_s"].get<double>());
  EXPECT_EQ(j["duration_s"].get<double>(), 1.0);
  EXPECT_NEAR(j["turnarounds"].get<double>(), 799.0, 1.0);
  EXPECT_NEAR(j["k_fringes_per_rad"].get<double>(), 85155.0, 1.0);
  EXPECT_NEAR(j["rw_true_deg_rth"].get<double>() / j["rw_theory_deg_rth"].get<double>(), 1.0, 0.15);
  EXPECT_GT(j["events"].get<double>(), 3.5e5);
  std::filesystem::remove(path);
}

TEST(Cli, SimulateSaysWhereAWarmingDithersFrequencyHasGot) {
  // The dither's resonance moves 0.4 Hz with τ = 2 s: after 5 s it runs at 400.367 Hz, its
  // last 256 half cycles (centred 0.16 s before the end) at 400.364, the mean since the start
  // 400.25.
  const auto path = temp_file("warming.json");
  const Result r = run("simulate --duration 5 --seed 1 --dither-warmup 0.4 --warmup-time 2 --json " + path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Hz over its last 256 half cycles"), std::string::npos) << r.output;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["dither_freq_recent_hz"].get<double>(), 400.0 + 0.4 * -std::expm1(-(5.0 - 0.16) / 2.0), 2e-3);
  EXPECT_NEAR(j["dither_freq_measured_hz"].get<double>(), 400.25, 0.01);
  std::filesystem::remove(path);
  EXPECT_EQ(run("simulate --duration 1 --dither-warmup 40").status, 2);  // 10 % of 400 Hz
}

TEST(Cli, SimulateSaysWhatTheDetectorsComparatorsDo) {
  // The level pattern read back as the virtual detector's constants, printed and in the JSON;
  // with the angle from the edges there is no pick-off to learn it at: null with the reason.
  const auto path = temp_file("readout.json");
  const Result r = run("simulate --duration 2 --seed 1 --quad-error 0.1 --offset-a 0.05 --offset-b -0.03 --json " +
                       path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("readout       quadrature error +0.100"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("comparator offsets A +0.050"), std::string::npos) << r.output;
  {
    std::ifstream in(path);
    const nlohmann::json j = nlohmann::json::parse(in);
    ASSERT_TRUE(j.contains("readout") && j["readout"].is_object()) << j.dump();
    EXPECT_NEAR(j["readout"]["quadrature_error_rad"].get<double>(), 0.1, 1e-3);
    EXPECT_NEAR(j["readout"]["comparator_offset_a"].get<double>(), 0.05, 1e-3);
    EXPECT_NEAR(j["readout"]["comparator_offset_b"].get<double>(), -0.03, 1e-3);
    EXPECT_GT(j["readout"]["pattern_fits"].get<double>(), 300.0);
  }
  const Result edges = run("simulate --duration 2 --seed 1 --no-pickoff --json " + path.string());
  ASSERT_EQ(edges.status, 0) << edges.output;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["readout"].is_null());
  EXPECT_NE(j["not_measured"]["readout"].get<std::string>().find("pick-off"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(Cli, TheDefaultAngleReadsTheRandomWalkOnA100MHzCard) {
  // Gyro 17 of docs/angle-source-study.md: a 30 cm square cavity dithered at 503.1 Hz on a
  // 100 MHz card. The pick-off's stamps round by up to 10 ns where the beat runs at its peak,
  // in a pattern the noise terms of the Allan curve partly take for white angle noise: its
  // compensated Allan ARW read 0.78 of the truth. The default (the edges) reads it. Since the
  // joint fit's ripple terms are exact near the vertex the model leaves a walk ≈ 12× smaller
  // (0.000028 deg/√h against 0.000365); the pick-off's curve then finds no τ^-½ term at all
  // (n/a), and the edges' reads 0.86 of the truth, at 20 s as at 60 s.
  const std::string gyro =
      "simulate --duration 20 --length 0.302 --shape square --dither-freq 503.101 --dither-amp 111.9 "
      "--dither-noise 0.052 --lockin 0.178 --beta 2.57 --offset-a -0.005 --offset-b -0.006 --quad-error 0.032 "
      "--seed 218 --json ";
  auto allan_over_truth = [&](const std::string& extra) {
    const auto path = temp_file("angle-source.json");
    const Result r = run(gyro + path.string() + extra);
    EXPECT_EQ(r.status, 0) << r.output;
    std::ifstream in(path);
    const nlohmann::json j = nlohmann::json::parse(in);
    std::filesystem::remove(path);
    const nlohmann::json& allan = j["arw_allan_compensated_deg_rth"];
    const double read = allan.is_number() ? allan.get<double>() : std::numeric_limits<double>::quiet_NaN();
    return std::pair{read / j["rw_true_compensated_deg_rth"].get<double>(), j["angle_source"].get<std::string>()};
  };
  const auto [by_default, source] = allan_over_truth("");
  EXPECT_EQ(source, "edges");
  EXPECT_NEAR(by_default, 1.0, 0.2);
  const auto [by_pickoff, pickoff] = allan_over_truth(" --angle-from pickoff");
  EXPECT_EQ(pickoff, "pickoff");
  EXPECT_FALSE(by_pickoff > 0.85) << "the pick-off angle read the walk (" << by_pickoff << " of the truth)";
}

TEST(Cli, TheoryPrintsTheEquations) {
  const Result r = run("theory --length 0.28 --lockin 0.05");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("eq. 6"), std::string::npos);
  EXPECT_NE(r.output.find("0.0031"), std::string::npos);  // deg/rt-h
  const Result bad = run("theory --length -1");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(lines(bad.output), 1);
  EXPECT_NE(bad.output.find("--length"), std::string::npos);
}

TEST(Cli, AllanOfTheNbs14Set) {
  const auto path = temp_file("nbs14.csv");
  {
    std::ofstream out(path);
    out << "index,value\n";  // a header line is skipped
    std::uint64_t n = 1234567890ULL;
    for (int i = 0; i < 1000; ++i) {
      out << i << "," << std::setprecision(17) << static_cast<double>(n) / 2147483647.0 << "\n";
      n = (16807ULL * n) % 2147483647ULL;
    }
  }
  const auto json_path = temp_file("nbs14.json");
  const Result r = run("allan " + path.string() + " --rate 1 --column 2 --taus 1,10,100 --json " +
                       json_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["tau_s"].size(), 3U);
  EXPECT_NEAR(j["oadev"][1].get<double>(), 9.159953e-2, 1e-7);
  EXPECT_NEAR(j["adev"][2].get<double>(), 3.897804e-2, 1e-7);
  EXPECT_NEAR(j["mdev"][1].get<double>(), 6.172376e-2, 1e-7);
  for (const char* key : {"oadev_lo", "oadev_hi", "edf"}) EXPECT_EQ(j[key].size(), 3U) << key;
  // Stable32's own phase file, as phase (angle) data: its HDEV and TDEV tables at τ = 128 s.
  const auto stable32 = temp_file("stable32.json");
  ASSERT_EQ(run("allan " RLGC_TEST_DATA "/allan/phasedat_PHASE.DAT --rate 1 --data angle --json " + stable32.string())
                .status,
            0);
  std::ifstream s32(stable32);
  const nlohmann::json k = nlohmann::json::parse(s32);
  ASSERT_EQ(k["tau_s"].size(), 8U);
  EXPECT_NEAR(k["hdev"][7].get<double>() / 3.8060e-02, 1.0, 1e-4);
  EXPECT_NEAR(k["tdev"][7].get<double>() / 1.3797e+00, 1.0, 1e-4);
  std::filesystem::remove(stable32);
  // Errors: a missing file, a bad rate, a non-number, a column that is not there.
  EXPECT_EQ(run("allan /nonexistent.csv --rate 1").status, 2);
  EXPECT_EQ(run("allan " + path.string() + " --rate 0").status, 2);
  EXPECT_EQ(run("allan " + path.string() + " --rate 1 --column 3").status, 2);
  EXPECT_EQ(run("allan " + path.string() + " --rate 1 --data phase").status, 2);
  // Too short for any τ: an error naming the file (it printed a table with no rows).
  const auto two = temp_file("two.txt");
  std::ofstream(two) << "1\n2\n";
  const Result short_run = run("allan " + two.string() + " --rate 1");
  EXPECT_EQ(short_run.status, 2);
  EXPECT_NE(short_run.output.find(two.string() + ": 2 values are too few"), std::string::npos) << short_run.output;
  // A curve that does not reach τ = 1 s has no σ(1 s): null with its reason, not 0.
  const Result slow = run("allan " + path.string() + " --rate 0.1 --column 2 --json " + json_path.string());
  ASSERT_EQ(slow.status, 0) << slow.output;
  std::ifstream slow_in(json_path);
  const nlohmann::json sj = nlohmann::json::parse(slow_in);
  EXPECT_TRUE(sj["sigma_at_1s"].is_null());
  EXPECT_EQ(sj["not_measured"]["sigma_at_1s"], "the curve does not reach τ = 1 s");
  EXPECT_GT(sj["arw"].get<double>(), 0.0);
  std::filesystem::remove(two);
  std::filesystem::remove(path);
  std::filesystem::remove(json_path);
}

TEST(Cli, PaperStudyHasEveryRow) {
  const auto json_path = temp_file("paper.json");
  const auto md_path = temp_file("results.md");
  const Result r =
      run("paper --duration 10 --cases paper --json " + json_path.string() + " --results " + md_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  // 3 lengths × 2 clocks × 3 estimators, and the 28 cm gyro's model with the angle from the edges
  ASSERT_EQ(j["rows"].size(), 20U);
  for (const auto& row : j["rows"]) {
    for (const char* key : {"length_m", "clock_hz", "estimator", "rw_true_uncompensated_deg_rth",
                            "rw_true_compensated_deg_rth", "rw_ratio", "arw_allan_uncompensated_deg_rth",
                            "arw_allan_compensated_deg_rth", "step_corr"}) {
      ASSERT_TRUE(row.contains(key)) << key;
    }
  }
  EXPECT_EQ(j["fig9_28cm_100MHz"]["model"].size(), 60U);
  EXPECT_FALSE(j["fig10_11_28cm_100MHz"]["joint"]["time_s"].empty());
  std::ifstream md(md_path);
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Against the paper's claim"), std::string::npos);
  EXPECT_EQ(run("paper --duration 1").status, 2);
  EXPECT_EQ(run("paper --duration 10 --cases some").status, 2);
  std::filesystem::remove(json_path);
  std::filesystem::remove(md_path);
}

TEST(Cli, PaperStudyGoesBeyondThePapersGyro) {
  // Every real-gyro case × estimator, each with the model's own check reported, and the
  // report's verdicts against the targets.
  const auto json_path = temp_file("real.json");
  const auto md_path = temp_file("real.md");
  const Result r =
      run("paper --duration 10 --cases real --json " + json_path.string() + " --results " + md_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  // (6 physics × 2 clocks + the time tagger) × (3 estimators + the model with the edges' angle)
  ASSERT_EQ(j["rows"].size(), 52U);
  std::set<std::string> cases;
  std::size_t from_edges = 0;
  std::size_t edges_with_arw = 0;
  for (const auto& row : j["rows"]) {
    cases.insert(row["case"].get<std::string>());
    EXPECT_EQ(row["model_disagreed"].is_null(), row["estimator"] != "model") << row.dump();
    if (row["angle_source"] == "edges") {
      ++from_edges;
      EXPECT_EQ(row["estimator"], "model");
      // A figure, or null where the curve gave no τ^-½ term (the tagger's compensated walk
      // lies below what 10 s of its white angle noise resolves): never a 0.
      const auto& arw = row["arw_allan_compensated_deg_rth"];
      if (!arw.is_null()) {
        EXPECT_GT(arw.get<double>(), 0.0) << row.dump();
        ++edges_with_arw;
      }
    }
  }
  EXPECT_EQ(from_edges, 13U);
  EXPECT_GE(edges_with_arw, 9U);
  EXPECT_EQ(cases, (std::set<std::string>{"harmonics", "warm-up", "drift walk", "detuned dither", "distorted dither",
                                          "warming dither", "time tagger"}));
  std::ifstream md(md_path);
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Beyond the paper's gyro"), std::string::npos);
  EXPECT_NE(text.find("time tagger, 1 ps"), std::string::npos);
  EXPECT_NE(text.find("The angle without a pick-off"), std::string::npos);
  std::filesystem::remove(json_path);
  std::filesystem::remove(md_path);
}

TEST(Cli, RecordReplayInfoExport) {
  const auto rlg = temp_file("session.rlg");
  const auto live_json = temp_file("live.json");
  const auto replay_json = temp_file("replay.json");
  const Result rec = run("record --source sim --duration 2 --seed 4 --output " + rlg.string() + " --json " +
                         live_json.string());
  ASSERT_EQ(rec.status, 0) << rec.output;
  const Result info = run("info " + rlg.string());
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("closed cleanly"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("0 bad"), std::string::npos) << info.output;
  const Result rep = run("replay " + rlg.string() + " --json " + replay_json.string());
  ASSERT_EQ(rep.status, 0) << rep.output;
  std::ifstream a(live_json);
  std::ifstream b(replay_json);
  const nlohmann::json live = nlohmann::json::parse(a);
  const nlohmann::json replay = nlohmann::json::parse(b);
  // The same keys as the live run, and identical compensator results.
  for (const char* key : {"rw_true_uncompensated_deg_rth", "rw_true_compensated_deg_rth", "rw_ratio",
                          "arw_allan_uncompensated_deg_rth", "arw_allan_compensated_deg_rth", "step_corr",
                          "lockin_estimated_dps", "beta_estimated_rad", "turnarounds", "rw_theory_deg_rth",
                          "rw_true_deg_rth", "fresnel_rms_rel"}) {
    ASSERT_TRUE(replay.contains(key)) << key;
    EXPECT_EQ(replay[key], live[key]) << key;
  }
  EXPECT_EQ(replay["events"], live["events"]);
  EXPECT_LT(live["recording"]["bytes_per_event"].get<double>(), 2.5);
  // Other settings on replay.
  const Result joint = run("replay " + rlg.string() + " --estimator joint --skip 2 --fit 8");
  EXPECT_EQ(joint.status, 0) << joint.output;
  const auto angle_csv = temp_file("angle.csv");
  const auto turns_csv = temp_file("turns.csv");
  const Result exp = run("export " + rlg.string() + " --angle " + angle_csv.string() + " --turnarounds " +
                         turns_csv.string());
  ASSERT_EQ(exp.status, 0) << exp.output;
  std::ifstream ang(angle_csv);
  int angle_lines = 0;
  for (std::string line; std::getline(ang, line);) ++angle_lines;
  EXPECT_NEAR(angle_lines, 1 + 1600, 3);  // header + 800 samples/s × 2 s
  // The turnaround table the session kept in the file is the one a replay recomputes.
  EXPECT_NE(info.output.find("rows of the session's turnaround table"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("turnaround-table chunks, matches the scan"), std::string::npos) << info.output;
  const auto kept_csv = temp_file("kept.csv");
  const Result kept = run("turnarounds " + rlg.string() + " --csv " + kept_csv.string());
  ASSERT_EQ(kept.status, 0) << kept.output;
  EXPECT_NE(kept.output.find("gyro 0"), std::string::npos) << kept.output;
  EXPECT_NE(kept.output.find("model (skip 0, fit 12)"), std::string::npos) << kept.output;  // the defaults
  std::ifstream recomputed(turns_csv);
  std::ifstream stored(kept_csv);
  const std::string recomputed_text{std::istreambuf_iterator<char>(recomputed), std::istreambuf_iterator<char>()};
  const std::string stored_text{std::istreambuf_iterator<char>(stored), std::istreambuf_iterator<char>()};
  EXPECT_GT(lines(stored_text), 1500);
  EXPECT_EQ(stored_text, recomputed_text);
  const Result span = run("turnarounds " + rlg.string() + " --from 0.5 --to 1");
  ASSERT_EQ(span.status, 0) << span.output;
  EXPECT_NE(span.output.find("found by the file's table index"), std::string::npos) << span.output;
  for (const std::string& bad : {std::string(" --from 2 --to 1"), std::string(" --from -1"), std::string(" --gyro x")}) {
    const Result r = run("turnarounds " + rlg.string() + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.output;
    EXPECT_EQ(lines(r.output), 1) << bad << ": " << r.output;
  }
  for (const auto& p : {rlg, live_json, replay_json, angle_csv, turns_csv, kept_csv}) std::filesystem::remove(p);
}

TEST(Cli, RecordingErrorsAreOneLine) {
  const auto text = temp_file("not_a_recording.rlg");
  {
    std::ofstream out(text);
    out << "just text\n";
  }
  for (const std::string& args : {"replay " + text.string(), "info " + text.string(),
                                  std::string("info /nonexistent.rlg"), "turnarounds " + text.string(),
                                  std::string("record --source usb --duration 1 --output /tmp/x.rlg"),
                                  std::string("record --duration 1 --output /nonexistent-dir/x.rlg"),
                                  std::string("replay ") + text.string() + " --speed fast"}) {
    const Result r = run(args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_EQ(lines(r.output), 1) << args << ": " << r.output;
  }
  std::filesystem::remove(text);
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "theory ", "simulate ", "allan ", "paper ", "record ", "replay ", "info ", "export ", "turnarounds "}) {
    const Result r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
  const Result sim = run("simulate --help");
  for (const char* flag : {"--length", "--shape", "--lockin", "--beta", "--dither-freq", "--dither-amp",
                           "--dither-noise", "--input-rate", "--clock", "--jitter", "--channels",
                           "--duration", "--seed", "--json"}) {
    EXPECT_NE(sim.output.find(flag), std::string::npos) << flag;
  }
  EXPECT_NE(sim.output.find("(Hz)"), std::string::npos);  // units in the help
}

// ---- rlgc bench / rlgc devices -------------------------------------------------------------

TEST(Bench, VirtualGyroSessionRecordsAndSummarises) {
  const auto rlg = temp_file("bench.rlg");
  const auto json_path = temp_file("bench.json");
  const Result r = run("bench --source sim --pace max --duration 2 --seed 3 --quiet --output " + rlg.string() +
                       " --json " + json_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ended         duration reached"), std::string::npos) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["ended"], "duration reached");
  EXPECT_GT(j["events"].get<std::uint64_t>(), 500000U);
  EXPECT_EQ(j["recording"]["events_written"], j["events"]);
  EXPECT_EQ(j["recording"]["events_dropped"], 0);
  ASSERT_EQ(j["gyros"].size(), 1U);
  EXPECT_GT(j["gyros"][0]["turnarounds_estimated"].get<int>(), 1500);
  EXPECT_GT(j["gyros"][0]["arw_allan_uncompensated_deg_rth"].get<double>(),
            2.0 * j["gyros"][0]["arw_allan_compensated_deg_rth"].get<double>());
  const Result info = run("info " + rlg.string());
  EXPECT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("closed cleanly"), std::string::npos) << info.output;
  // The recording replays through the same pipeline with the same events.
  const Result again = run("bench --source replay:" + rlg.string() + " --quiet");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find(fmt_events(j["events"].get<std::uint64_t>())), std::string::npos) << again.output;
  std::filesystem::remove(rlg);
  std::filesystem::remove(json_path);
}

TEST(Bench, CtrlCEndsCleanlyWithTheFileClosed) {
  const auto rlg = temp_file("ctrl_c.rlg");
  const auto out = temp_file("ctrl_c.txt");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    FILE* f = std::freopen(out.c_str(), "w", stdout);
    (void)f;
    dup2(fileno(stdout), fileno(stderr));
    execl(RLGC_BINARY, RLGC_BINARY, "bench", "--source", "sim", "--output", rlg.c_str(), nullptr);
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // paced: 1.5 s of gyro
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("ended         interrupted (Ctrl-C)"), std::string::npos) << text;
  EXPECT_NE(text.find("Allan ARW"), std::string::npos) << text;
  const Result info = run("info " + rlg.string());
  EXPECT_NE(info.output.find("closed cleanly"), std::string::npos) << info.output;
  std::filesystem::remove(rlg);
  std::filesystem::remove(out);
}

TEST(Bench, BadSourceAndMissingCardAreOneLineErrors) {
  Result r = run("bench --source usb-ish --no-record");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--source must be auto, sim, usb[:SERIAL], sigrok:DRIVER[:KEY=VALUE...] or replay:FILE"), std::string::npos) << r.output;
  r = run("bench --source usb:NOPE --no-record");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("NOPE"), std::string::npos) << r.output;
  r = run("bench --source replay:/nonexistent.rlg");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  r = run("bench --usb-id 12:zz --source sim --no-record");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--usb-id"), std::string::npos) << r.output;
  r = run("devices");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("no counter card (1209:4c47) is connected"), std::string::npos) << r.output;
}

TEST(Bench, FiguresCoverTheWholeSessionWhateverTheHistory) {
  // --history bounds the GUI's live plots only: the summary is over all 12 s either way,
  // and the same.
  const auto with_history = temp_file("history.json");
  const auto whole = temp_file("whole.json");
  const auto table = temp_file("turns.csv");
  Result r = run("bench --source sim --pace max --duration 12 --history 4 --no-record --quiet --json " +
                 with_history.string() + " --turnarounds " + table.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("bench --source sim --pace max --duration 12 --no-record --quiet --json " + whole.string());
  ASSERT_EQ(r.status, 0) << r.output;
  auto load = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  const nlohmann::json a = load(with_history);
  const nlohmann::json b = load(whole);
  EXPECT_FALSE(a.contains("figures_cover_last_s"));
  const auto samples = a["gyros"][0]["angle_samples"].get<std::size_t>();
  EXPECT_GE(samples, 12U * 800U - 2U);
  EXPECT_LE(samples, 12U * 800U + 2U);
  for (const char* key : {"angle_samples", "arw_allan_uncompensated_deg_rth", "arw_allan_compensated_deg_rth"}) {
    EXPECT_EQ(a["gyros"][0][key], b["gyros"][0][key]) << key;
  }
  EXPECT_GT(a["gyros"][0]["arw_allan_uncompensated_deg_rth"].get<double>(),
            2.0 * a["gyros"][0]["arw_allan_compensated_deg_rth"].get<double>());
  // The whole turnaround table went to disk as the session ran: one row per turnaround.
  std::ifstream rows(table);
  std::size_t lines_read = 0;
  for (std::string line; std::getline(rows, line);) ++lines_read;
  EXPECT_EQ(lines_read, 1U + a["gyros"][0]["turnarounds"].get<std::size_t>());
  std::filesystem::remove(table);
  std::filesystem::remove(with_history);
  std::filesystem::remove(whole);
}

// ---- gyro profiles -------------------------------------------------------------------------

namespace {

std::string write_text(const std::string& name, const std::string& text) {
  const auto path = temp_file(name);
  std::ofstream(path) << text;
  return path.string();
}

constexpr const char* kProfileHead = "schema = \"rlgc.gyro-profile\"\nschema_version = 1\n";

}  // namespace

TEST(Profiles, AProfileSetsTheEstimatorAndAFlagOverridesItOnce) {
  const std::string profile = write_text(
      "sim0.toml", std::string(kProfileHead) + "[gyro]\nserial = \"SIM-0\"\n[estimator]\nkind = \"joint\"\nfit = 12\n");
  const auto json_path = temp_file("profile.json");
  Result r = run("simulate --duration 1 --profile " + profile + " --json " + json_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  {
    std::ifstream in(json_path);
    EXPECT_EQ(nlohmann::json::parse(in)["estimator"], "joint");
  }
  r = run("simulate --duration 1 --profile " + profile + " --estimator model --json " + json_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(json_path);
  EXPECT_EQ(nlohmann::json::parse(in)["estimator"], "model");
  const std::string note = "estimator.kind = model from the flags overrides joint from profile " + profile;
  const auto first = r.output.find(note);
  EXPECT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(note, first + 1), std::string::npos) << r.output;  // printed once
  std::filesystem::remove(profile);
  std::filesystem::remove(json_path);
}

TEST(Profiles, EveryBadProfileIsOneLineNamingTheFileAndPlace) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"[gyro]\nserial = = 1\n", "not valid TOML"},
      {"[gyro]\nserial = \"SIM-0\"\nperimeter_m = \"long\"\n", "gyro.perimeter_m must be a number"},
      {"[gyro]\nserial = \"NOT-HERE\"\n", "gyro NOT-HERE is not on this source (its gyros: SIM-0)"},
      {"[gyro]\nserial = \"SIM-0\"\n[estimator]\nfit = 1\n", "fit must be >= 5"},
  };
  for (const auto& [body, words] : cases) {
    const std::string profile = write_text("bad.toml", std::string(kProfileHead) + body);
    const Result r = run("simulate --duration 1 --profile " + profile);
    EXPECT_EQ(r.status, 2) << body << r.output;
    EXPECT_EQ(lines(r.output), 1) << body << r.output;
    EXPECT_NE(r.output.find(words), std::string::npos) << body << r.output;
    EXPECT_NE(r.output.find("--profile"), std::string::npos) << body << r.output;
  }
  const std::string newer =
      write_text("newer.toml", "schema = \"rlgc.gyro-profile\"\nschema_version = 7\n[gyro]\nserial = \"SIM-0\"\n");
  const Result r = run("bench --source sim --pace max --duration 1 --no-record --quiet --profile " + newer);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(newer + ":2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("schema version 7"), std::string::npos) << r.output;
  std::filesystem::remove(newer);
}

TEST(Profiles, AnUnknownKeyIsAWarningWithItsPlace) {
  const std::string profile =
      write_text("unknown.toml", std::string(kProfileHead) + "[gyro]\nserial = \"SIM-0\"\ncolour = \"red\"\n");
  const Result r = run("simulate --duration 1 --profile " + profile);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(profile + ":5:1: unknown key 'gyro.colour' (ignored)"), std::string::npos) << r.output;
  std::filesystem::remove(profile);
}

TEST(Profiles, SimulatorFlagsDoNotDescribeACardOrAFile) {
  Result r = run("bench --source usb --lockin 0.1 --no-record");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("--lockin describes the virtual gyro"), std::string::npos) << r.output;
  r = run("bench --source replay:/x.rlg --seed 3");
  EXPECT_NE(r.output.find("--seed describes the virtual gyro"), std::string::npos) << r.output;
}

// ---- rlgc calibrate ------------------------------------------------------------------------

TEST(Calibrate, BadInputIsOneLine) {
  const auto rlg = temp_file("calib_short.rlg");
  ASSERT_EQ(run("record --duration 12 --seed 9 --output " + rlg.string()).status, 0);
  const std::vector<std::pair<std::string, std::string>> cases{
      {"calibrate", "give RECORDING files"},
      {"calibrate " + rlg.string() + " --grid fit=1", "--grid: fit must be >= 5"},
      {"calibrate " + rlg.string() + " --grid colour=red", "unknown key 'colour'"},
      {"calibrate " + rlg.string() + " --train 1.5", "--train must be in (0, 1)"},
      {"calibrate " + rlg.string() + " --gyro NOPE", "--gyro NOPE is not in the recordings (they carry: SIM-0)"},
      {"calibrate " + rlg.string(), "calibration needs at least"},
      {"calibrate " + rlg.string() + " --output /nonexistent-dir", "--output: '/nonexistent-dir' is not a directory"},
      {"calibrate /nonexistent.rlg", "cannot read"},
  };
  // Progress lines ("rlgc: decoding FILE") may come first in a log; the error is one line.
  auto error_lines = [](const std::string& out) {
    int n = 0;
    for (std::size_t at = 0; (at = out.find("rlgc: error:", at)) != std::string::npos; ++at) ++n;
    return n;
  };
  for (const auto& [args, words] : cases) {
    const Result r = run(args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_EQ(error_lines(r.output), 1) << args << ": " << r.output;
    const std::size_t at = r.output.find("rlgc: error:");
    EXPECT_EQ(r.output.find('\n', at), r.output.size() - 1) << args << ": " << r.output;  // the last line, whole
    EXPECT_NE(r.output.find(words), std::string::npos) << args << ": " << r.output;
  }
  std::filesystem::remove(rlg);
}

TEST(Calibrate, CheckSaysWhetherTheGyroStillMatches) {
  const auto rlg = temp_file("calib_check.rlg");
  ASSERT_EQ(run("record --duration 30 --seed 10 --output " + rlg.string()).status, 0);
  auto profile = [](double lockin_dps) {
    return std::string(kProfileHead) +
           "[gyro]\nserial = \"SIM-0\"\n[lockin]\nrate_deg_per_s = " + std::to_string(lockin_dps) +
           "\nrate_sigma_deg_per_s = 0.001\nbeta_rad = 0.0\nbeta_sigma_rad = 0.05\n"
           "[quality]\narw_test_deg_rth = 0.00012\narw_test_lo_deg_rth = 0.0001\narw_test_hi_deg_rth = 0.00015\n";
  };
  const std::string same = write_text("check_same.toml", profile(0.048));
  const std::string other = write_text("check_other.toml", profile(0.08));
  Result r = run("calibrate --check " + same + " " + rlg.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("the gyro still matches its profile"), std::string::npos) << r.output;
  r = run("calibrate --check " + other + " " + rlg.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("Ω_L           DOES NOT MATCH"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no longer matches its profile: recalibrate"), std::string::npos) << r.output;
  for (const auto& p : {same, other}) std::filesystem::remove(p);
  std::filesystem::remove(rlg);
}
