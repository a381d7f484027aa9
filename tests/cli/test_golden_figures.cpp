// SPDX-License-Identifier: GPL-3.0-or-later
// The figures of rlgc simulate, bench, record and replay for fixed seeds stay what they were
// when tests/data/golden was captured (by tests/data/golden/capture.sh): the same numbers
// (exactly, but for rounding in the streaming summary's Allan and correlation sums: below
// 1e-9). First captured with the rlgc of commit 6ad2c30, before the session engine replaced
// the per-command loops, to show that refactor changed no figure; recaptured when the model
// estimator gained harmonics, its bank of memories and its consistency check, and every fit
// began to assume the dither frequency measured from the turnarounds (issue 12: the
// first-order model's figures moved by 6e-6 relative with the measured frequency alone), and
// the Allan noise-term fit was repeated over the τ where angle noise is a small share; and
// recaptured when the small Cholesky solves changed their order of rounding (≤ 1.3e-8), and
// when the joint fit's second pass summed its normal equations in another order (≤ 2.1e-8),
// and when the comparators' level pattern came into the angle and the joint fit, and when
// the edge fit's re-centring stopped on convergence, and when the lock-in model's young
// filters re-solved sooner, and when the joint fit's lock-in ripple became the exact
// first-order (Fresnel) response near the vertex, and when the default window became skip 0,
// fit 12, and when the simulator's truth left out the lock-in ripple at its samples, and when
// the joint fit's odd motion term took a changing dither amplitude exactly, and when the edge
// angle's first pass started from the last window's zero (all by design; capture.sh says by
// how much), and when the summary gained the Allan ARWs' 95 % intervals (keys added), and
// when the ARW fit left out a flicker term it does not resolve (by design), and when the edge
// fit, started from a prediction that held, sampled at the zero of its one fit, and when
// that prediction took the zeros' own spacing, and when the fit's carrier did too (all three
// by design).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace {

int run(const std::string& args) {
  const std::string cmd = std::string(RLGC_BINARY) + " " + args + " > /dev/null 2>&1";
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

std::string temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rlgc_test_golden_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

nlohmann::json load(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

/// The relative difference rounding may make (issue 14 asks 1e-9 of a streaming Allan).
constexpr double kRoundingRel = 1e-9;
/// An angle (rad) near zero has no relative scale: the estimated β of a gyro whose β is 0
/// moves by 1e-12 rad when a fit's sums are added in another order. Angles are also allowed
/// this much absolutely.
constexpr double kRoundingAngle_rad = 1e-9;

/// Keys that measure the machine, not the gyro, or name a temporary file (the notes do: a
/// profile's setting overridden "from recording /tmp/…").
bool machine_key(const std::string& k) {
  return k == "wall_time_s" || k == "realtime_factor" || k == "cpu_s" || k == "cpu_percent_of_one_core" ||
         k == "max_rss_mb" || k == "path" || k == "file" || k == "recording" || k == "source" || k == "notes";
}

/// Every value of the golden file is in the new one and equal. A figure that was written as
/// 0 because it was not measured is now null (with its reason); that is the one difference
/// allowed. Keys the new output adds are not checked here.
void expect_same(const nlohmann::json& golden, const nlohmann::json& now, const std::string& where) {
  if (golden.is_object()) {
    for (const auto& [k, v] : golden.items()) {
      if (machine_key(k)) continue;
      // Gone with the bounded history: the figures always cover the whole session now.
      if (k == "figures_cover_last_s" && v.is_null()) continue;
      ASSERT_TRUE(now.contains(k)) << where << "/" << k;
      expect_same(v, now[k], where + "/" + k);
    }
  } else if (golden.is_array()) {
    ASSERT_EQ(golden.size(), now.size()) << where;
    for (std::size_t i = 0; i < golden.size(); ++i) expect_same(golden[i], now[i], where + "[" + std::to_string(i) + "]");
  } else if (golden.is_number() && now.is_null()) {
    EXPECT_EQ(golden.get<double>(), 0.0) << where << ": measured before, not now";
  } else if (golden.is_number_float() && now.is_number()) {
    // Since the summary became streaming (whole-session figures in bounded memory) the Allan
    // phase is summed as rates, not τ0 times them, and the step correlation is taken in one
    // pass: the same figures up to rounding, which this bounds.
    const double g = golden.get<double>();
    const double n = now.get<double>();
    const bool angle = where.size() > 4 && where.compare(where.size() - 4, 4, "_rad") == 0;
    const double allowed = std::max(kRoundingRel * std::abs(g), angle ? kRoundingAngle_rad : 0.0);
    EXPECT_LE(std::abs(n - g), allowed) << where << ": " << g << " → " << n;
  } else {
    EXPECT_EQ(golden, now) << where;
  }
}

void check(const std::string& name, const std::string& args) {
  const std::string out = temp(name + ".json");
  ASSERT_EQ(run(args + " --json " + out), 0) << args;
  expect_same(load(std::string(RLGC_GOLDEN_DIR) + "/" + name + ".json"), load(out), name);
  std::filesystem::remove(out);
}

}  // namespace

TEST(GoldenFigures, Simulate) {
  check("simulate_model", "simulate --duration 4 --seed 11");
  check("simulate_joint_2gyros_20MHz", "simulate --duration 4 --seed 11 --gyros 2 --estimator joint --clock 20e6");
  check("simulate_paper_15cm", "simulate --duration 4 --seed 11 --estimator paper --length 0.15");
}

TEST(GoldenFigures, Bench) {
  check("bench_sim", "bench --source sim --pace max --duration 4 --seed 11 --no-record --quiet");
}

TEST(GoldenFigures, RecordAndReplay) {
  const std::string rlg = temp("r.rlg");
  check("record", "record --source sim --duration 4 --seed 12 --output " + rlg);
  check("replay_model", "replay " + rlg);
  check("replay_joint_2_8", "replay " + rlg + " --estimator joint --skip 2 --fit 8");
  std::filesystem::remove(rlg);
}
