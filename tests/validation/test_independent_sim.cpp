// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc against a simulator it did not write (validation/independent_gyro_sim.cpp: a resonator
// dither with its own noise, a second lock-in harmonic, comparator offsets, a quadrature
// error, an 80 MHz tagger, a PTU file): the figures rlgc reads from its file, through import,
// replay and the compensator, checked against the truth that simulator computed itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

/// How far a session's steps erred, turnaround by turnaround, against the change of the
/// simulator's lock-in error between the dither's zeros around each (its zeros= file), from
/// `from_s` on: the steps applied, the joint fits' own, and the true steps' size.
struct StepErrors {
  std::size_t turnarounds = 0;
  double applied_rms_rad = 0.0;
  double fit_rms_rad = 0.0;
  double true_rms_rad = 0.0;
};

/// The rows of a CSV file with a header, as the named columns' numbers.
std::vector<std::vector<double>> csv_columns(const std::filesystem::path& path, const std::vector<std::string>& names) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::vector<std::size_t> at;
  for (const std::string& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    EXPECT_NE(it, header.end()) << n << " in " << path;
    at.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> columns(names.size());
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (std::stringstream c(line); std::getline(c, line, ',');) cells.push_back(line);
    for (std::size_t k = 0; k < at.size(); ++k) columns[k].push_back(std::stod(cells.at(at[k])));
  }
  return columns;
}

StepErrors step_errors(const std::filesystem::path& zeros, const std::filesystem::path& turns, double from_s) {
  const auto z = csv_columns(zeros, {"time_s", "lockin_error_rad"});
  const auto t = csv_columns(turns, {"time_s", "applied_step_rad", "fit_step_rad"});
  StepErrors e;
  for (std::size_t i = 0; i < t[0].size(); ++i) {
    const auto after = std::lower_bound(z[0].begin(), z[0].end(), t[0][i]);
    if (t[0][i] < from_s || after == z[0].begin() || after == z[0].end()) continue;
    const auto k = static_cast<std::size_t>(after - z[0].begin());
    const double step = z[1][k] - z[1][k - 1];
    e.applied_rms_rad += (t[1][i] - step) * (t[1][i] - step);
    e.fit_rms_rad += (t[2][i] - step) * (t[2][i] - step);
    e.true_rms_rad += step * step;
    ++e.turnarounds;
  }
  const double n = static_cast<double>(std::max<std::size_t>(e.turnarounds, 1));
  e.applied_rms_rad = std::sqrt(e.applied_rms_rad / n);
  e.fit_rms_rad = std::sqrt(e.fit_rms_rad / n);
  e.true_rms_rad = std::sqrt(e.true_rms_rad / n);
  return e;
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
  // fits then err 3.8× the steps' size (0.085 rad RMS against steps of 0.022) and 3.6× what
  // their residuals claim. The model, which learns from many of them, still predicts the
  // steps; the consistency check that took the fits' word blended it with them at 11 % of
  // the turnarounds, and the steps it applied erred by 0.0265 rad, more than the steps
  // themselves (7f09339); measuring the fits' honesty against the model, 0.0031. Checked
  // against the simulator's own lock-in error at the dither's zeros, turnaround by
  // turnaround: this compensated angle's Allan curve, 4 s long, is not a walk the noise terms
  // describe (χ² 36 on 6 degrees of freedom), so it gives no ARW to compare.
  const auto dir = rlgc::test::fresh_dir("rlgc-independent-rough-steps");
  const Simulated s = simulate("rough", "duration=4 force_wander=0.015 zeros=" + (dir / "zeros.csv").string());
  const std::string turns = (dir / "turns.csv").string();
  const auto exported = run_command(kRlgc + " export " + s.recording + kGyro + " --angle-from pickoff --turnarounds " + turns);
  ASSERT_EQ(exported.status, 0) << exported.output;
  const StepErrors e = step_errors(dir / "zeros.csv", turns, 1.0);
  RecordProperty("applied_error_over_steps", std::to_string(e.applied_rms_rad / e.true_rms_rad));
  ASSERT_GT(e.turnarounds, 2000U);
  EXPECT_LT(e.applied_rms_rad, 0.5 * e.true_rms_rad);
  EXPECT_GT(e.fit_rms_rad, 2.0 * e.true_rms_rad);  // what the fits alone would have done
}

TEST(IndependentSimulator, ADitherDrawnOnceACycleIsCompensatedThroughThePickoff) {
  // The dither of methods.md taken at its word: a rate A·sin ωt whose amplitude is drawn
  // afresh every cycle (5 % RMS) and runs linearly from one cycle's value to the next. Its
  // pick-off reads the walk as the truth says and the model compensates it; the edges' fit
  // cannot follow an amplitude whose slope jumps every cycle (white angle noise ≈ 900 deg/h at
  // τ₀), the noise terms do not describe its curve, and the summary says so and names the
  // pick-off.
  const Simulated s = simulate("per-cycle", "duration=4 dither_model=linear cycle_phase=0");
  const nlohmann::json g = replay(s, "--angle-from pickoff");
  const double truth = s.truth["lockin_rw_deg_per_rt_h"];
  const double uncompensated = g["arw_allan_uncompensated_deg_rth"];
  const double compensated = g["arw_allan_compensated_deg_rth"];
  RecordProperty("uncompensated_over_truth", std::to_string(uncompensated / truth));
  RecordProperty("truth_over_compensated", std::to_string(truth / compensated));
  EXPECT_NEAR(uncompensated / truth, 1.0, 0.1);
  EXPECT_GT(truth / compensated, 15.0);
  EXPECT_FALSE(g.contains("warnings")) << g["warnings"];

  const nlohmann::json e = replay(s, "--angle-from edges");
  EXPECT_TRUE(e["arw_allan_uncompensated_deg_rth"].is_null());
  EXPECT_TRUE(e["arw_allan_compensated_deg_rth"].is_null());
  ASSERT_TRUE(e["warnings"].is_array());
  EXPECT_NE(e["warnings"][0].get<std::string>().find("--angle-from pickoff"), std::string::npos) << e["warnings"];
}

}  // namespace
