// SPDX-License-Identifier: GPL-3.0-or-later
// Calibration on virtual-gyro recordings with known constants: the capture refits exactly
// what a session would fit, the choice is near the best of the grid and beats the defaults
// on held-out data, Ω_L is found within its uncertainty, a profile warm-starts the model,
// --check tells a changed gyro, and bad input is refused with the reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/session/calibration_run.hpp"
#include "rlgc/session/result_collector.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/session_error.hpp"
#include "support/fresh_dir.hpp"

using namespace rlgc;
using namespace rlgc::session;

namespace {

std::filesystem::path temp_dir(const std::string& name) { return test::fresh_dir("rlgc_test_calib_" + name); }

/// Records the virtual gyro (unpaced) into `path`.
void record(const std::string& path, double duration_s, const std::function<void(sim::VirtualCardConfig&)>& edit = {}) {
  SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = Pacing::max;
  c.duration_s = duration_s;
  c.arw_refresh_s = 0.0;
  if (edit) edit(c.source.simulator);
  c.recording.enabled = true;
  c.recording.path = path;
  Session s(c);
  (void)s.run();
}

/// A grid small enough for a test, wide enough to hold a better window than the default.
calib::Grid small_grid() { return calib::Grid::parse("skip=0+1,fit=12+16+20,forgetting=0.9995+0.9998"); }

CalibrateConfig config_for(const std::string& recording, const std::filesystem::path& out, unsigned jobs = 2) {
  CalibrateConfig c;
  c.recordings = {recording};
  c.grid = small_grid();
  c.jobs = jobs;
  c.output_dir = out.string();
  c.date_utc = "2026-12-15T00:00:00Z";
  return c;
}

const std::string& shared_recording() {
  static const std::string path = [] {
    const std::string p = (temp_dir("shared") / "gyro.rlg").string();
    record(p, 110.0);
    return p;
  }();
  return path;
}

const CalibrationOutcome& shared_outcome() {
  static const CalibrationOutcome out = run_calibration(config_for(shared_recording(), temp_dir("shared_out")));
  return out;
}

/// Keeps every window and angle sample a session shows (what calibration's decode pass keeps).
struct Tap final : SessionObserver {
  calib::GyroCapture cap;
  [[nodiscard]] std::string_view name() const override { return "tap"; }
  void on_start(const SessionStart& s) override { cap.clock_hz = s.clock_hz; }
  void on_block(const EventBlock& block) override {
    for (const TurnaroundTruth& t : block.turnarounds) {
      if (t.gyro == 0) cap.truth.push_back(t);
    }
  }
  void on_window(std::size_t, std::size_t, const TurnaroundWindow& w, std::uint32_t r, std::uint64_t seg) override {
    cap.add(w, r, seg);
  }
  void on_results(std::size_t, std::span<const TurnaroundRecord>, std::span<const AngleSample> a) override {
    cap.angles.insert(cap.angles.end(), a.begin(), a.end());
  }
};

/// The recording replayed into a capture with 20 crossings a side (wider than any window
/// the tests refit), as calibration makes it.
std::shared_ptr<Tap> capture_of(const std::string& rlg) {
  SessionConfig cc;
  cc.source.spec = "replay:" + rlg;
  cc.compensators = {CompensatorSpec{"capture", {}, 20}};
  Session cs(cc);
  auto tap = std::make_shared<Tap>();
  cs.subscribe(tap);
  (void)cs.run();
  tap->cap.k_fringes_per_rad = cs.start().gyros[0].compensators[0].k_fringes_per_rad;
  tap->cap.dither_freq_hz = 400.0;
  return tap;
}

}  // namespace

TEST(Calibration, RefittingTheCaptureIsWhatASessionWouldFit) {
  const std::string rlg = (temp_dir("refit") / "r.rlg").string();
  record(rlg, 5.0);
  for (const auto& [kind, skip, fit] : {std::tuple{EstimatorKind::model, 1, 10}, std::tuple{EstimatorKind::joint, 3, 7}}) {
    // The session itself, with this setting.
    SessionConfig c;
    c.source.spec = "replay:" + rlg;
    c.overrides.estimator.kind = kind;
    c.overrides.estimator.skip = skip;
    c.overrides.estimator.fit = fit;
    Session s(c);
    auto collected = std::make_shared<ResultCollector>();
    s.subscribe(collected);
    (void)s.run();
    const auto& live = collected->results()[0][0].turns;
    // The same setting replayed from a capture made with the widest window.
    const auto tap = capture_of(rlg);
    calib::Candidate cand;
    cand.kind = kind;
    cand.skip = skip;
    cand.fit = fit;
    const calib::WindowFits fits = calib::fit_window(tap->cap, cand);
    ASSERT_EQ(fits.fits.size(), live.size());
    for (std::size_t i = 0; i < live.size(); ++i) {
      ASSERT_EQ(fits.fits[i].step_rad, live[i].fit_step_rad) << i;
      ASSERT_EQ(tap->cap.turns[i].t_ref_s, live[i].time_s) << i;
    }
    // The sweep refits a group of windows at once, in blocks of turnarounds, sharing each
    // turnaround's terms: the same fits as one window at a time.
    std::vector<calib::Candidate> group;
    for (const auto& [gs, gf] : {std::pair{0, 4}, std::pair{skip, fit}, std::pair{4, 16}, std::pair{2, 9}}) {
      calib::Candidate g = cand;
      g.skip = gs;
      g.fit = gf;
      group.push_back(g);
    }
    calib::Candidate paper = cand;
    paper.kind = EstimatorKind::paper;
    group.push_back(paper);
    std::vector<calib::WindowFits> together(group.size());
    std::vector<calib::WindowFits*> out;
    for (std::size_t k = 0; k < group.size(); ++k) {
      calib::start_fits(tap->cap, group[k], together[k]);
      out.push_back(&together[k]);
    }
    const std::size_t half = tap->cap.turns.size() / 2;
    calib::fit_windows(tap->cap, group, out, half, tap->cap.turns.size());
    calib::fit_windows(tap->cap, group, out, 0, half);
    for (std::size_t k = 0; k < group.size(); ++k) {
      const calib::WindowFits alone = calib::fit_window(tap->cap, group[k]);
      ASSERT_EQ(alone.fits.size(), together[k].fits.size());
      for (std::size_t i = 0; i < alone.fits.size(); ++i) {
        ASSERT_EQ(alone.fits[i].ok, together[k].fits[i].ok) << k << " " << i;
        ASSERT_EQ(alone.fits[i].step_rad, together[k].fits[i].step_rad) << k << " " << i;
        ASSERT_EQ(alone.fits[i].vertex_phase_rad, together[k].fits[i].vertex_phase_rad) << k << " " << i;
        ASSERT_EQ(alone.fits[i].curvature_rad_per_s2, together[k].fits[i].curvature_rad_per_s2) << k << " " << i;
      }
    }
  }
}

TEST(Calibration, RefitsFollowTheModelIntoTheSecondHarmonicsRipple) {
  // A gyro with lock-in harmonics: once the session's model carries them, its fits also fit
  // the second harmonic's ripple; calibration's evaluation must make the same switch at the
  // same turnaround, or the model it learns differs from the session's.
  const std::string rlg = (temp_dir("refit_h2") / "r.rlg").string();
  record(rlg, 6.0, [](sim::VirtualCardConfig& c) { c.gyros[0].lockin_harmonics = {{2, 0.3, 0.7}, {3, 0.15, 1.9}}; });
  SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.arw_refresh_s = 0.0;
  Session s(c);
  const SessionSummary summary = s.run();
  const CompensationFigures& live = summary.gyros.at(0).compensations.at(0);
  ASSERT_TRUE(live.model_health && live.model_health->harmonics.size() >= 1U) << "the bank never chose harmonics";

  const auto tap = capture_of(rlg);
  const calib::Candidate cand;  // the defaults, as the session
  const calib::WindowFits fits = calib::fit_window(tap->cap, cand);
  const calib::Score score = calib::evaluate(tap->cap, fits, cand, calib::TimeRange{0.0, 1e9});
  ASSERT_TRUE(score.learned.has_value());
  EXPECT_EQ(score.learned->lockin_rad_per_s, live.lockin_rad_per_s.value());
  EXPECT_EQ(score.learned->beta_rad, live.beta_rad.value());
  // (Without the switch — the fits without the ripple everywhere — β differed: checked when
  // this test was written, with the switch removed from evaluate.)
}

TEST(Calibration, ChoosesNearTheBestAndBeatsTheDefaultsOnHeldOutData) {
  const CalibrationOutcome& out = shared_outcome();
  ASSERT_TRUE(out.complete);
  ASSERT_EQ(out.gyros.size(), 1U);
  const calib::CalibrationReport& r = out.gyros[0].report;
  ASSERT_TRUE(r.chosen);
  EXPECT_TRUE(out.gyros[0].simulated);
  // The chosen window's true random walk on the test part is within 10 % of the best
  // window's in the grid (windows compared at the chosen forgetting factor).
  const calib::ConfigResult& chosen = r.rows[*r.chosen];
  double best_true = 1e300;
  for (const calib::ConfigResult& row : r.rows) {
    ASSERT_TRUE(row.test.truth);
    if (row.candidate.forgetting != chosen.candidate.forgetting) continue;
    best_true = std::min(best_true, row.test.truth->rw_compensated_rad_per_rt_s);
  }
  EXPECT_LE(chosen.test.truth->rw_compensated_rad_per_rt_s, 1.10 * best_true) << chosen.candidate.label();
  // The default window (skip 0, fit 12) is not the best this gyro can do: calibration beats it.
  EXPECT_NE(chosen.candidate, r.baseline.candidate);
  EXPECT_LT(chosen.test.arw.arw, r.baseline.test.arw.arw);
  EXPECT_LT(chosen.test.truth->rw_compensated_rad_per_rt_s, 0.8 * r.baseline.test.truth->rw_compensated_rad_per_rt_s);
  // Train and test are apart by the model's longest memory.
  EXPECT_NEAR(r.gap_s, 1.0 / (1.0 - 0.9998) / 800.0, 1e-9);
}

TEST(Calibration, AFifteenCentimetreGyroOnATwentyMegahertzCardGetsABetterWindow) {
  // Fewer fringes per turnaround and 50 ns ticks: the default window is not this gyro's best.
  const auto dir = temp_dir("coarse");
  const std::string rlg = (dir / "coarse.rlg").string();
  record(rlg, 110.0, [](sim::VirtualCardConfig& c) {
    c.clock_hz = 20e6;
    c.gyros[0].perimeter_m = 0.15;
    c.seed = 21;
  });
  const CalibrationOutcome out = run_calibration(config_for(rlg, dir));
  const calib::CalibrationReport& r = out.gyros.at(0).report;
  ASSERT_TRUE(r.chosen);
  const calib::ConfigResult& chosen = r.rows[*r.chosen];
  EXPECT_NE(chosen.candidate, r.baseline.candidate);
  // Better on the held-out part, by the Allan ARW and by the truth.
  EXPECT_LT(chosen.test.arw.arw, r.baseline.test.arw.arw);
  EXPECT_LT(chosen.test.truth->rw_compensated_rad_per_rt_s, r.baseline.test.truth->rw_compensated_rad_per_rt_s);
  std::filesystem::remove_all(dir);
}

TEST(Calibration, SeveralRecordingsAreEachHeldOutOnce) {
  const auto dir = temp_dir("loro");
  const std::string a = (dir / "a.rlg").string();
  const std::string b = (dir / "b.rlg").string();
  // The coarse gyro of the test above (15 cm, 50 ns ticks): the default window is not its
  // best, so each fold's choice has room to beat it. (A clean wide-band gyro, Ω_L 0.2 deg/s,
  // served until its bank stopped predicting the fits' second-order bias as a harmonic: the
  // default window is then within 0.3 % of its best.)
  const auto coarse = [](std::uint64_t seed) {
    return [seed](sim::VirtualCardConfig& c) {
      c.clock_hz = 20e6;
      c.gyros[0].perimeter_m = 0.15;
      c.seed = seed;
    };
  };
  record(a, 45.0, coarse(41));
  record(b, 45.0, coarse(42));
  CalibrateConfig c = config_for(a, dir);
  c.recordings = {a, b};
  const CalibrationOutcome out = run_calibration(c);
  const calib::CalibrationReport& r = out.gyros.at(0).report;
  ASSERT_TRUE(r.chosen);
  EXPECT_NE(r.method.find("leave one recording out (2 recordings)"), std::string::npos) << r.method;
  ASSERT_EQ(r.folds.size(), 2U);
  EXPECT_EQ(r.folds[0].held_out, a);
  EXPECT_EQ(r.folds[1].held_out, b);
  ASSERT_TRUE(r.baseline.test.truth);
  for (const calib::Fold& f : r.folds) {
    ASSERT_TRUE(f.test.ok && f.test.truth);
    // Each fold's choice, tested on the recording it did not see, beats the defaults there.
    EXPECT_LT(f.test.truth->rw_compensated_rad_per_rt_s, r.baseline.test.truth->rw_compensated_rad_per_rt_s);
  }
  EXPECT_EQ(r.recordings.size(), 2U);
  std::filesystem::remove_all(dir);
}

TEST(Calibration, IdentifiesTheLockinWithinItsUncertainty) {
  const calib::CalibrationReport& r = shared_outcome().gyros[0].report;
  ASSERT_TRUE(r.lockin.ok);
  const double truth = deg_per_s_to_rad_per_s(0.05);
  // σ is the regression's noise alone. With the angle from the edges it is 8.6e-6 deg/s
  // (3.0e-5 from the pick-off's noisier angle), small enough to show the estimate's own
  // systematic error, 0.063 % here: the allowance holds 0.1 % of Ω_L for it.
  constexpr double kSystematicFraction = 1e-3;
  EXPECT_LT(std::abs(r.lockin.lockin_rad_per_s - truth),
            3.0 * r.lockin.lockin_sigma_rad_per_s + kSystematicFraction * truth)
      << rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s) << " ± " << rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s);
  EXPECT_LT(std::abs(std::remainder(r.lockin.beta_rad - 0.0, kTwoPi)), 3.0 * r.lockin.beta_sigma_rad + 1e-3);
  EXPECT_LT(r.lockin.lockin_sigma_rad_per_s, 0.01 * truth);
  ASSERT_TRUE(r.dither.ok);
  EXPECT_NEAR(r.dither.freq_hz, 400.0, 4.0 * r.dither.freq_sigma_hz + 1e-3);
  EXPECT_NEAR(rad_per_s_to_deg_per_s(r.dither.peak_rate_rad_per_s), 100.0, 1.0);
}

TEST(Calibration, FollowsADriftingBetaToTheLockinAndLetsASessionLearnItAfresh) {
  // β turns by 0.1 rad/s: 4 rad over the recording. A fit with one β over the whole of it
  // reads the mean of a turning vector, |sinc(2 rad)| = 0.45 of Ω_L.
  constexpr double kBetaRate_rad_per_s = 0.1;
  const std::string rlg = (temp_dir("beta_drift") / "drift.rlg").string();
  record(rlg, 40.0, [](sim::VirtualCardConfig& c) {
    c.seed = 31;
    c.gyros[0].beta_drift_rad_per_s = kBetaRate_rad_per_s;
  });
  const auto tap = capture_of(rlg);
  calib::Candidate cand;
  cand.kind = EstimatorKind::model;
  const calib::WindowFits fits = calib::fit_window(tap->cap, cand);
  const calib::TimeRange all = tap->cap.extent();
  const calib::LockinEstimate e = calib::identify_lockin(tap->cap, fits, all);
  ASSERT_TRUE(e.ok);
  EXPECT_TRUE(e.beta_turned);
  const double truth = deg_per_s_to_rad_per_s(0.05);
  EXPECT_LT(std::abs(e.lockin_rad_per_s - truth), 3.0 * e.lockin_sigma_rad_per_s + 0.01 * truth)
      << rad_per_s_to_deg_per_s(e.lockin_rad_per_s) << " ± " << rad_per_s_to_deg_per_s(e.lockin_sigma_rad_per_s);
  // Its σ the regression's: blocks of a constant Ω_L scatter only by their noise about it.
  EXPECT_LT(e.lockin_sigma_rad_per_s, 0.01 * truth);
  EXPECT_NEAR(e.beta_drift_rad_per_h, kBetaRate_rad_per_s * kSecondsPerHour, 4.0 * e.beta_drift_sigma_rad_per_h + 3.6);
  // β as it stood at the end, the blocks unwrapped along the drift (no jump of 2π).
  EXPECT_NEAR(e.beta_at_s, all.to_s, 1e-9);
  EXPECT_LT(std::abs(std::remainder(e.beta_rad - kBetaRate_rad_per_s * all.to_s, kTwoPi)), 3.0 * e.beta_sigma_rad + 0.02);
  for (std::size_t b = 1; b < e.blocks.size(); ++b) {
    EXPECT_GT(e.blocks[b].beta_rad - e.blocks[b - 1].beta_rad, 0.0) << b;
    EXPECT_LT(e.blocks[b].beta_rad - e.blocks[b - 1].beta_rad, 1.0) << b;
  }
  // A part that learns afresh is scored on its steady state: the compensator runs from the
  // start, the ARW and the truth are read after the model's first memory (here 12.5 s of 40),
  // where its young, noisier estimates are behind it.
  const calib::Candidate slow{EstimatorKind::model, 2, 16, 0.9999};
  const calib::WindowFits slow_fits = calib::fit_window(tap->cap, slow);
  const double memory_s = slow.memory_turnarounds() / (2.0 * tap->cap.dither_freq_hz);
  const calib::Score whole = calib::evaluate(tap->cap, slow_fits, slow, all);
  const calib::Score steady = calib::evaluate(tap->cap, slow_fits, slow, all, std::nullopt, all.from_s + memory_s);
  ASSERT_TRUE(whole.ok && steady.ok && whole.truth && steady.truth);
  EXPECT_EQ(steady.turnarounds, whole.turnarounds);
  EXPECT_NEAR(steady.data_s, all.length_s() - memory_s, 1e-9);
  EXPECT_LT(steady.truth->matched, whole.truth->matched);
  EXPECT_LT(steady.truth->rw_compensated_rad_per_rt_s, whole.truth->rw_compensated_rad_per_rt_s);
  EXPECT_LT(steady.arw.arw, whole.arw.arw);
  EXPECT_NEAR(steady.arw.arw / steady.truth->rw_compensated_rad_per_rt_s, 1.0, 0.25)
      << rad_per_rt_s_to_deg_per_rt_h(steady.arw.arw) << " against the truth's "
      << rad_per_rt_s_to_deg_per_rt_h(steady.truth->rw_compensated_rad_per_rt_s);
  // A profile that says so: a session does not start its model from that β.
  calib::GyroProfile p;
  p.gyro.serial = "SIM-0";
  p.lockin.rate_deg_per_s = rad_per_s_to_deg_per_s(e.lockin_rad_per_s);
  p.lockin.beta_rad = e.beta_rad;
  p.lockin.beta_drift_rad_per_h = e.beta_drift_rad_per_h;
  p.lockin.beta_drift_sigma_rad_per_h = e.beta_drift_sigma_rad_per_h;
  const auto path = temp_dir("beta_drift_profile") / "SIM-0.toml";
  std::ofstream(path) << calib::to_toml(p);
  const calib::LoadedProfile loaded = calib::load_profile(path.string());
  ASSERT_TRUE(loaded.profile.lockin.beta_drifts());
  SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.profile_paths = {path.string()};
  c.duration_s = 2.0;
  Session s(c);
  auto collected = std::make_shared<ResultCollector>();
  s.subscribe(collected);
  const SessionSummary summary = s.run();
  EXPECT_TRUE(collected->results()[0][0].turns.front().learning);
  EXPECT_GT(summary.gyros[0].compensations[0].learning_s, 0.0);
  EXPECT_TRUE(std::any_of(summary.notes.begin(), summary.notes.end(),
                          [](const std::string& n) { return n.find("learns Ω_L and β afresh") != std::string::npos; }));
  // Without the drift the same profile warm-starts it.
  p.lockin.beta_drift_rad_per_h.reset();
  p.lockin.beta_drift_sigma_rad_per_h.reset();
  std::ofstream(path) << calib::to_toml(p);
  Session warm(c);
  auto warm_collected = std::make_shared<ResultCollector>();
  warm.subscribe(warm_collected);
  (void)warm.run();
  EXPECT_FALSE(warm_collected->results()[0][0].turns.front().learning);
}

TEST(Calibration, TheProfileIsWrittenOnceAndWarmStartsTheModel) {
  const CalibrationOutcome& out = shared_outcome();
  const std::string& path = out.gyros[0].profile_path;
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(std::filesystem::path(path).filename(), "SIM-0-20261215.toml");
  const calib::LoadedProfile p = calib::load_profile(path);
  EXPECT_TRUE(p.warnings.empty());
  ASSERT_TRUE(p.profile.lockin.rate_deg_per_s && p.profile.quality.arw_test_deg_rth && p.profile.calibration.date_utc);
  EXPECT_EQ(*p.profile.calibration.date_utc, "2026-12-15T00:00:00Z");
  // A session with the profile predicts from its first turnaround: no learning phase.
  SessionConfig c;
  c.source.spec = "replay:" + shared_recording();
  c.profile_paths = {path};
  c.duration_s = 5.0;
  Session s(c);
  auto collected = std::make_shared<ResultCollector>();
  s.subscribe(collected);
  const SessionSummary summary = s.run();
  for (const TurnaroundRecord& t : collected->results()[0][0].turns) ASSERT_FALSE(t.learning);
  EXPECT_EQ(summary.gyros[0].compensations[0].learning_s, 0.0);
  // Calibrating again never overwrites it.
  const CalibrationOutcome again = run_calibration(config_for(shared_recording(), std::filesystem::path(path).parent_path()));
  EXPECT_EQ(std::filesystem::path(again.gyros[0].profile_path).filename(), "SIM-0-20261215-2.toml");
}

TEST(Calibration, TheSameBytesWithAnyNumberOfJobs) {
  const auto a = temp_dir("jobs1");
  const auto b = temp_dir("jobs2");
  (void)run_calibration(config_for(shared_recording(), a, 1));
  (void)run_calibration(config_for(shared_recording(), b, 2));
  // Byte for byte, but for the output directory's own name in the reports.
  auto text = [](const std::filesystem::path& dir, const char* f) {
    std::ifstream in(dir / f);
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t at = s.find(dir.string()); at != std::string::npos; at = s.find(dir.string(), at)) {
      s.replace(at, dir.string().size(), "OUT");
    }
    return s;
  };
  for (const char* f : {"calib-report.json", "calib-report.csv", "calib-report.md", "SIM-0-20261215.toml"}) {
    const std::string sa = text(a, f);
    EXPECT_FALSE(sa.empty()) << f;
    EXPECT_TRUE(sa == text(b, f)) << f;
  }
}

TEST(Calibration, CheckTellsAChangedGyro) {
  const std::string& profile = shared_outcome().gyros[0].profile_path;
  const auto dir = temp_dir("check");
  const std::string same = (dir / "same.rlg").string();
  const std::string changed = (dir / "changed.rlg").string();
  record(same, 40.0, [](sim::VirtualCardConfig& c) { c.seed = 77; });
  record(changed, 40.0, [](sim::VirtualCardConfig& c) {
    c.seed = 78;
    c.gyros[0].lockin_deg_per_s = 0.065;  // its mirrors got dirtier
  });
  const SessionConfig plain;
  const CheckOutcome ok = check_recording(profile, same, plain);
  EXPECT_TRUE(ok.result.pass);
  for (const calib::CheckItem& i : ok.result.items) EXPECT_TRUE(i.pass) << i.name << ": " << i.detail;
  const CheckOutcome bad = check_recording(profile, changed, plain);
  EXPECT_FALSE(bad.result.pass);
  bool lockin_failed = false;
  for (const calib::CheckItem& i : bad.result.items) lockin_failed = lockin_failed || (i.name == "Ω_L" && !i.pass);
  EXPECT_TRUE(lockin_failed);
}

TEST(Calibration, StoppedItWritesThePartialReportAndNoProfile) {
  const auto dir = temp_dir("stopped");
  std::stop_source stop;
  const CalibrationOutcome out = run_calibration(
      config_for(shared_recording(), dir, 1),
      [&](const std::string& what, double done, double) {
        if (what.starts_with("sweeping") && done >= 2) stop.request_stop();
      },
      stop.get_token());
  EXPECT_FALSE(out.complete);
  EXPECT_TRUE(out.gyros.at(0).profile_path.empty());
  EXPECT_FALSE(std::filesystem::exists(dir / "SIM-0-20261215.toml"));
  std::ifstream in(dir / "calib-report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_GE(j["gyros"][0]["rows"].size(), 2U);
}

TEST(Calibration, BadInputIsRefusedWithTheReason) {
  const auto dir = temp_dir("bad");
  const std::string short_one = (dir / "short.rlg").string();
  record(short_one, 20.0);
  auto message = [&](const CalibrateConfig& c) -> std::string {
    try {
      (void)run_calibration(c);
    } catch (const SessionError& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string too_little = message(config_for(short_one, dir));
  EXPECT_NE(too_little.find("calibration needs at least"), std::string::npos) << too_little;
  EXPECT_NE(too_little.find("record at least"), std::string::npos) << too_little;
  CalibrateConfig unknown = config_for(shared_recording(), dir);
  unknown.gyro = "G-NONE";
  EXPECT_NE(message(unknown).find("gyro G-NONE is not in the recordings (they carry: SIM-0)"), std::string::npos);
  for (const char* grid : {"fit=1", "skip=3-1", "estimator=paper", "colour=red", "fit=60,skip=50", "forgetting=2"}) {
    EXPECT_THROW((void)calib::Grid::parse(grid), std::invalid_argument) << grid;
  }
  // A damaged recording: its bad chunk is skipped and said, with how much data was used.
  const std::string damaged = (dir / "damaged.rlg").string();
  std::filesystem::copy_file(shared_recording(), damaged);
  {
    std::fstream f(damaged, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(std::filesystem::file_size(damaged) / 2));
    const char junk[64] = {'x'};
    f.write(junk, sizeof junk);
  }
  const CalibrationOutcome out = run_calibration(config_for(damaged, dir));
  ASSERT_EQ(out.recordings.size(), 1U);
  EXPECT_GE(out.recordings[0].chunks_bad, 1U);
  ASSERT_FALSE(out.notes.empty());
  EXPECT_NE(out.notes[0].find("damaged chunk(s) skipped; calibrated on the"), std::string::npos) << out.notes[0];
}
