// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc against a simulator it did not write (validation/independent_gyro_sim.cpp: a resonator
// dither with its own noise, a second lock-in harmonic, comparator offsets, a quadrature
// error, an 80 MHz tagger, a PTU file): the figures rlgc reads from its file, through import,
// replay and the compensator, checked against the truth that simulator computed itself.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "support/command_run.hpp"
#include "support/fresh_dir.hpp"

namespace {

using rlgc::test::run_command;

const std::string kRlgc = RLGC_BINARY;
const std::string kSim = RLGC_INDEPENDENT_SIM;
// What the simulator's gyro is, as a bench engineer would tell rlgc: the nominal dither
// frequency (the resonator runs at 512.3 Hz), the cavity and the bench.
const std::string kGyro = " --length 0.22 --shape square --dither-freq 512 --latitude 48.1";
const std::string kMap = " --map 1:A+,2:A-,3:B+,4:B-,5:P+";

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

struct Simulated {
  nlohmann::json truth;
  std::string recording;
};

/// The simulator's file for `args`, imported into a recording.
Simulated simulate(const std::string& name, const std::string& args) {
  const auto dir = rlgc::test::fresh_dir("rlgc-independent-" + name);
  const std::string ptu = (dir / "gyro.ptu").string();
  const std::string truth = (dir / "truth.json").string();
  const auto sim = run_command(kSim + " " + args + " out=" + ptu + " truth=" + truth);
  EXPECT_EQ(sim.status, 0) << sim.output;
  Simulated s;
  s.recording = (dir / "gyro.rlg").string();
  const auto imported = run_command(kRlgc + " import " + ptu + kMap + kGyro + " --output " + s.recording);
  EXPECT_EQ(imported.status, 0) << imported.output;
  s.truth = read_json(truth);
  return s;
}

nlohmann::json replay(const Simulated& s, const std::string& options) {
  const std::string json = s.recording + ".summary.json";
  const auto r = run_command(kRlgc + " replay " + s.recording + " " + options + " --json " + json);
  EXPECT_EQ(r.status, 0) << r.output;
  // A one-gyro summary is the gyro's own figures.
  return read_json(json);
}

TEST(IndependentSimulator, ASmoothResonatorDitherIsReadAndCompensatedAsItsTruthSays) {
  // 4 s of a 22 cm square gyro: Ω_L 0.08 deg/s, β 1.1, a second harmonic of 0.15, offsets
  // +2 % and −1.5 %, quadrature error 0.03 rad; the dither's amplitude wanders by 2 % through its
  // drive. The pick-off's angle, so that the Allan deviation shows the walk in 4 s.
  const Simulated s = simulate("smooth", "duration=4 force_wander=0");
  const nlohmann::json g = replay(s, "--angle-from pickoff");
  const double truth = s.truth["lockin_rw_deg_per_rt_h"];
  const double uncompensated = g["arw_allan_uncompensated_deg_rth"];
  const double compensated = g["arw_allan_compensated_deg_rth"];
  RecordProperty("uncompensated_over_truth", std::to_string(uncompensated / truth));
  RecordProperty("truth_over_compensated", std::to_string(truth / compensated));
  // Measured: 1.013 and 30×.
  EXPECT_NEAR(uncompensated / truth, 1.0, 0.1);
  EXPECT_GT(truth / compensated, 15.0);
  // What the model learned and the readout measured, against what the simulator was given.
  EXPECT_NEAR(g["lockin_estimated_dps"].get<double>() / 0.08, 1.0, 0.03);
  EXPECT_NEAR(g["beta_estimated_rad"].get<double>(), 1.1, 0.05);
  EXPECT_NEAR(g["model_health"]["harmonics_relative"][0].get<double>(), 0.15, 0.02);
  EXPECT_NEAR(g["readout"]["quadrature_error_rad"].get<double>(), 0.03, 0.002);
  EXPECT_NEAR(g["readout"]["comparator_offset_a"].get<double>(), 0.02, 0.001);
  EXPECT_NEAR(g["readout"]["comparator_offset_b"].get<double>(), -0.015, 0.001);
  EXPECT_NEAR(g["dither_freq_measured_hz"].get<double>(), s.truth["dither_freq_hz"].get<double>(), 0.005);

  // The edges' angle: the dither's fit leaves white angle noise 55× the pick-off's at τ₀ on
  // this dither (its amplitude's rate follows the drive's noise), which hides the compensated
  // walk in 4 s (95 % bound 2e17× the estimate). The uncompensated walk still reads; the
  // compensated alignment time is n/a, and the summary says the pick-off reads the walk.
  const nlohmann::json e = replay(s, "--angle-from edges");
  EXPECT_NEAR(e["arw_allan_uncompensated_deg_rth"].get<double>() / truth, 1.0, 0.25);
  EXPECT_TRUE(e["alignment_time_uncompensated_s"].is_number());
  EXPECT_TRUE(e["alignment_time_compensated_s"].is_null());
  EXPECT_NE(e["not_measured"]["alignment_time_compensated_s"].get<std::string>().find("not resolved"), std::string::npos);
  ASSERT_TRUE(e["warnings"].is_array());
  EXPECT_NE(e["warnings"][0].get<std::string>().find("--angle-from pickoff"), std::string::npos) << e["warnings"];
  // With the pick-off's angle nothing is said: the walk is resolved.
  EXPECT_FALSE(g.contains("warnings")) << g["warnings"];
}

TEST(IndependentSimulator, FitsThatADitherShakenByAWhiteForceSpoilDoNotOverruleTheModel) {
  // The same gyro, its dither also shaken by a white force (1.5 % of amplitude): the joint
  // fits then err 3.7× the steps' size and 3.5× what their residuals claim. The model, which
  // learns from many of them, still predicts the steps; the consistency check that took the
  // fits' word blended it with them and compensated to 1.26× the uncompensated walk (this 4 s:
  // 0.00586 against 0.00464 deg/√h); measuring the fits' honesty against the model, 0.74×.
  const Simulated s = simulate("rough", "duration=4 force_wander=0.015");
  const nlohmann::json g = replay(s, "--angle-from pickoff");
  const double uncompensated = g["arw_allan_uncompensated_deg_rth"];
  const double compensated = g["arw_allan_compensated_deg_rth"];
  RecordProperty("compensated_over_uncompensated", std::to_string(compensated / uncompensated));
  EXPECT_LT(compensated, 0.9 * uncompensated);
}

}  // namespace
