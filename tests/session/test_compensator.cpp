// SPDX-License-Identifier: GPL-3.0-or-later
// The live compensator on the virtual gyro, run as a session: targets of the estimators,
// robustness to chatter, lost edges and gaps, streaming in blocks of any size.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/session/result_collector.hpp"
#include "rlgc/session/session.hpp"

using namespace rlgc;
using namespace rlgc::sim;

namespace {

struct SessionRun {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  std::vector<TurnaroundTruth> truth;
  CompensatorCounters counters;
  std::optional<double> lockin_rad_per_s;
  std::optional<double> beta_rad;
  double k = 0.0;
};

using Edit = std::function<void(EventBlock&, std::size_t)>;

/// The virtual card with each block edited before anyone sees it (a lost edge, a gap).
class EditedCard final : public EventSource {
 public:
  EditedCard(const VirtualCardConfig& c, Edit edit) : card_(c), edit_(std::move(edit)) {}
  [[nodiscard]] const SourceInfo& info() const override { return card_.info(); }
  bool read(EventBlock& block) override {
    if (!card_.read(block)) return false;
    edit_(block, index_++);
    return true;
  }

 private:
  VirtualCard card_;
  Edit edit_;
  std::size_t index_ = 0;
};

session::SessionConfig session_config(const VirtualCardConfig& card_config, const calib::EstimatorSection& e) {
  session::SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = session::Pacing::max;
  c.source.simulator = card_config;
  c.duration_s = card_config.duration_s;
  c.overrides.estimator = e;
  c.arw_refresh_s = 0.0;
  return c;
}

/// Runs the card through a session with these estimator settings; `edit` (if any) changes
/// each block first.
SessionRun run_with(const VirtualCardConfig& card_config, const calib::EstimatorSection& e, const Edit& edit = {},
                    AngleSource angle = AngleSource::automatic) {
  session::SessionConfig c = session_config(card_config, e);
  c.angle_source = angle;
  const GyroParams& p = card_config.gyros[0];
  std::unique_ptr<session::Session> s;
  if (edit) {
    // A source of the test's own: the session knows only what the flags would tell it.
    c.overrides.gyro.k_fringes_per_rad = p.k_fringes_per_rad();
    c.overrides.gyro.dither_freq_hz = p.dither_freq_hz;
    s = std::make_unique<session::Session>(c, std::make_unique<EditedCard>(card_config, edit));
  } else {
    s = std::make_unique<session::Session>(c);
  }
  auto collected = std::make_shared<session::ResultCollector>();
  s->subscribe(collected);
  const session::SessionSummary summary = s->run();
  SessionRun r;
  r.k = p.k_fringes_per_rad();
  r.turns = collected->results()[0][0].turns;
  r.angles = collected->results()[0][0].angles;
  r.truth = collected->truth()[0];
  const session::CompensationFigures& f = summary.gyros.at(0).compensations.at(0);
  r.counters = f.counters;
  r.lockin_rad_per_s = f.lockin_rad_per_s;
  r.beta_rad = f.beta_rad;
  return r;
}

SessionRun run(const VirtualCardConfig& card_config, EstimatorKind kind, const Edit& edit = {},
               double forgetting = EstimatorSettings{}.forgetting, bool adaptive = true,
               AngleSource angle = AngleSource::automatic) {
  calib::EstimatorSection e;
  e.kind = kind;
  e.forgetting = forgetting;
  e.adaptive_memory = adaptive;
  return run_with(card_config, e, edit, angle);
}

/// The same with the angle from the pick-off: the tests of that path.
SessionRun run_pickoff(const VirtualCardConfig& card_config, EstimatorKind kind, const Edit& edit = {}) {
  return run(card_config, kind, edit, EstimatorSettings{}.forgetting, true, AngleSource::pickoff);
}

VirtualCardConfig card(double duration_s, double clock_hz = 100e6) {
  VirtualCardConfig c;
  c.duration_s = duration_s;
  c.clock_hz = clock_hz;
  return c;
}

double ratio(const SessionRun& r, double dither_freq_hz = 400.0) {
  const TruthComparison t = compare_with_truth(r.turns, r.truth, r.k, dither_freq_hz);
  return t.rw_uncompensated_rad_per_rt_s / t.rw_compensated_rad_per_rt_s;
}

}  // namespace

TEST(Compensator, ModelMeetsItsTargetAt100MHz) {
  const SessionRun r = run(card(10.0), EstimatorKind::model);
  EXPECT_GT(ratio(r), 15.0);
}

TEST(Compensator, ModelWalkIsAsLowWithAnInputRate) {
  // A bench gyro always turns (the earth's rate, a rate table). The truth's compensated walk
  // read 4-10x higher at 100-3600 deg/h while the compensated angle's Allan deviation did not
  // move: the lock-in ripple at the truth's samples, bounded, was counted as walk once the
  // input rate made it differ from sample to sample (truth.hpp). 10 s at 28 cm, 100 MHz.
  VirtualCardConfig still = card(10.0);
  still.gyros[0].input_rate_deg_per_h = 0.0;
  VirtualCardConfig turning = still;
  turning.gyros[0].input_rate_deg_per_h = 3600.0;
  const double still_ratio = ratio(run(still, EstimatorKind::model));
  const double turning_ratio = ratio(run(turning, EstimatorKind::model));
  RecordProperty("ratio_still", std::to_string(still_ratio));
  RecordProperty("ratio_3600_deg_per_h", std::to_string(turning_ratio));
  EXPECT_GT(still_ratio, 150.0);
  EXPECT_GT(turning_ratio, 150.0);
  EXPECT_GT(turning_ratio, 0.5 * still_ratio);
}

TEST(Compensator, ModelPredictsNoHarmonicOnACleanWideBandGyro) {
  // Ω_L 0.2 deg/s, clean comparators, 100 MHz: the joint fits' second-order bias (a pattern
  // in 2ψ_v, ∝ Ω_L²) is large here and the bank predicted it as a harmonic: 123x against
  // 727x for the first-order model alone (30 s). The bank must do as well as that model.
  VirtualCardConfig wide = card(10.0);
  wide.gyros[0].lockin_deg_per_s = 0.2;
  calib::EstimatorSection bank;
  bank.kind = EstimatorKind::model;
  calib::EstimatorSection first_order = bank;
  first_order.harmonics = 1;
  const double bank_ratio = ratio(run_with(wide, bank));
  const double first_ratio = ratio(run_with(wide, first_order));
  RecordProperty("ratio_bank", std::to_string(bank_ratio));
  RecordProperty("ratio_first_order", std::to_string(first_ratio));
  EXPECT_GT(bank_ratio, 0.8 * first_ratio);
  EXPECT_GT(bank_ratio, 200.0);
}

TEST(Compensator, ModelMeetsItsTargetAt20MHz) {
  const SessionRun r = run(card(10.0, 20e6), EstimatorKind::model);
  EXPECT_GT(ratio(r), 10.0);
}

TEST(Compensator, JointMeetsItsTargetAt100MHz) {
  const SessionRun r = run(card(5.0), EstimatorKind::joint);
  EXPECT_GT(ratio(r), 4.0);
}

TEST(Compensator, PaperEstimatorIsReportedAsItIs) {
  // The one-sided extrapolations amplify timing noise and lock-in tails (methods.md §4):
  // it must run and produce estimates; its effect is measured, not assumed.
  const SessionRun r = run(card(2.0), EstimatorKind::paper);
  EXPECT_EQ(r.counters.estimated, r.counters.turnarounds);
  EXPECT_GT(r.counters.turnarounds, 790U);
  EXPECT_TRUE(std::isfinite(ratio(r)));
}

TEST(Compensator, LearnsLockinAndBeta) {
  VirtualCardConfig c = card(10.0);
  c.gyros[0].beta_rad = 1.2;
  c.gyros[0].lockin_deg_per_s = 0.08;
  const SessionRun r = run(c, EstimatorKind::model);
  ASSERT_TRUE(r.lockin_rad_per_s && r.beta_rad);
  EXPECT_NEAR(rad_per_s_to_deg_per_s(*r.lockin_rad_per_s), 0.08, 0.08 * 0.06);
  EXPECT_NEAR(*r.beta_rad, 1.2, 0.05);
}

TEST(Compensator, TracksDriftingLockin) {
  // Ω_L rises to 1.4× at t = 10 s and is back at 1× at 20 s: far faster than a thermal drift.
  VirtualCardConfig c = card(20.0);
  c.gyros[0].lockin_drift = 0.4;
  c.gyros[0].drift_period_s = 40.0;
  c.gyros[0].beta_drift_rad_per_s = 0.02;
  const double tracking = ratio(run(c, EstimatorKind::model));
  // One memory without forgetting: the whole run's average.
  const double frozen = ratio(run(c, EstimatorKind::model, {}, 1.0, false));
  EXPECT_GT(tracking, 10.0);
  EXPECT_GT(tracking, 1.5 * frozen);
}

TEST(Compensator, ChatterIsMergedIntoOneTurnaround) {
  VirtualCardConfig c = card(2.0);
  c.gyros[0].detector.noise_rms = 0.03;
  c.gyros[0].detector.noise_bandwidth_hz = 5e6;
  const SessionRun r = run(c, EstimatorKind::joint);
  EXPECT_GT(r.counters.chatter_folded, 100U);  // noise really chattered
  const TruthComparison t = compare_with_truth(r.turns, r.truth, r.k, 400.0);
  // Every true turnaround is found once.
  EXPECT_EQ(t.matched, t.truth_turnarounds);
  EXPECT_NEAR(static_cast<double>(r.turns.size()), static_cast<double>(r.truth.size()), 2.0);
}

TEST(Compensator, LostEdgeResetsInsteadOfMiscounting) {
  // Drop one B edge in block 50.
  const SessionRun r = run(card(1.0), EstimatorKind::joint, [](EventBlock& b, std::size_t i) {
    if (i != 50) return;
    for (auto it = b.events.begin(); it != b.events.end(); ++it) {
      if (it->channel == 1) {
        b.events.erase(it);
        break;
      }
    }
  });
  EXPECT_EQ(r.counters.resets, 1U);
  // The angle output says where continuity broke; nothing after it is a wrong correction.
  std::size_t breaks = 0;
  for (const auto& a : r.angles) breaks += a.after_reset ? 1U : 0U;
  EXPECT_EQ(breaks, 2U);  // the start of the output, and the lost edge
  EXPECT_GT(r.turns.size(), 780U);
}

TEST(Compensator, GapResetsCleanly) {
  // Block 30 loses its second half to a device overflow, marked as a gap.
  const SessionRun r = run(card(1.0), EstimatorKind::model, [](EventBlock& b, std::size_t i) {
    if (i != 30 || b.events.size() < 10) return;
    const std::size_t half = b.events.size() / 2;
    const Tick from = b.events[half].tick;
    const Tick to = b.events.back().tick;
    b.events.erase(b.events.begin() + static_cast<std::ptrdiff_t>(half), b.events.end() - 1);
    b.gaps.push_back(StreamGap{from, to});
  });
  EXPECT_EQ(r.counters.resets, 1U);
  for (std::size_t i = 1; i < r.angles.size(); ++i) {
    if (r.angles[i].after_reset) {
      EXPECT_GT(r.angles[i].time_s, 0.30);  // the gap is in block 30 (0.30 … 0.31 s)
      EXPECT_LT(r.angles[i].time_s, 0.32);
    }
  }
  // No turnaround is estimated from crossings on both sides of the gap.
  for (const auto& t : r.turns) EXPECT_FALSE(t.time_s > 0.305 && t.time_s < 0.31);
}

TEST(Compensator, BlockSizeDoesNotChangeTheOutput) {
  VirtualCardConfig a = card(0.5);
  a.block_s = 0.05;
  VirtualCardConfig b = a;
  b.block_s = 0.0007;
  const SessionRun ra = run(a, EstimatorKind::model);
  const SessionRun rb = run(b, EstimatorKind::model);
  ASSERT_EQ(ra.turns.size(), rb.turns.size());
  for (std::size_t i = 0; i < ra.turns.size(); ++i) {
    EXPECT_EQ(ra.turns[i].applied_step_rad, rb.turns[i].applied_step_rad);
  }
  ASSERT_EQ(ra.angles.size(), rb.angles.size());
  for (std::size_t i = 0; i < ra.angles.size(); ++i) {
    EXPECT_EQ(ra.angles[i].compensated_rad, rb.angles[i].compensated_rad);
  }
}

TEST(Compensator, ThreadsDoNotChangeTheOutput) {
  // Three gyros of different lock-in and dither, blocks of ≈ 70 000 events (the threads'
  // path), one with a gap: one thread and three give the same turnarounds and angle bit for bit.
  VirtualCardConfig cfg = card(1.0);
  cfg.block_s = 0.05;
  cfg.gyros = std::vector<GyroParams>(3);
  cfg.gyros[1].lockin_deg_per_s = 0.07;
  cfg.gyros[2].dither_freq_hz = 430.0;
  VirtualCard source(cfg);
  std::vector<GyroCompensatorConfig> configs(3);
  for (std::size_t g = 0; g < 3; ++g) {
    configs[g].k_fringes_per_rad = cfg.gyros[g].k_fringes_per_rad();
    configs[g].dither_freq_hz = cfg.gyros[g].dither_freq_hz;
  }
  Compensator one(source.info().channels, source.info().clock, configs);
  Compensator three(source.info().channels, source.info().clock, configs);
  three.set_threads(3);
  ASSERT_EQ(three.threads(), 3U);
  std::array<std::vector<TurnaroundRecord>, 2> turns;
  std::array<std::vector<AngleSample>, 2> angles;
  EventBlock block;
  std::size_t largest = 0;
  std::vector<std::uint64_t> gyro_events(3, 0);  // counted here, per event
  for (std::size_t i = 0; source.read(block); ++i) {
    if (i == 7) {
      const std::size_t half = block.events.size() / 2;
      block.gaps.push_back(StreamGap{block.events[half].tick, block.events[half + 100].tick});
      block.events.erase(block.events.begin() + static_cast<std::ptrdiff_t>(half),
                         block.events.begin() + static_cast<std::ptrdiff_t>(half + 100));
    }
    largest = std::max(largest, block.events.size());
    for (const CrossingEvent& e : block.events) {
      if (const auto route = source.info().channels.route(e.channel)) ++gyro_events[route->gyro];
    }
    one.process(block);
    three.process(block);
    one.take(turns[0], angles[0]);
    three.take(turns[1], angles[1]);
  }
  one.finish();
  three.finish();
  one.take(turns[0], angles[0]);
  three.take(turns[1], angles[1]);
  EXPECT_GT(largest, 20000U);
  for (std::size_t g = 0; g < 3; ++g) {
    EXPECT_EQ(one.gyro(g).counters().resets, 1U) << g;
    EXPECT_EQ(three.gyro(g).counters().resets, 1U) << g;
    EXPECT_EQ(one.gyro(g).counters().turnarounds, three.gyro(g).counters().turnarounds) << g;
  }
  ASSERT_GT(turns[0].size(), 2000U);
  ASSERT_EQ(turns[0].size(), turns[1].size());
  for (std::size_t i = 0; i < turns[0].size(); ++i) {
    ASSERT_EQ(turns[0][i].gyro, turns[1][i].gyro) << i;
    ASSERT_EQ(turns[0][i].time_s, turns[1][i].time_s) << i;
    ASSERT_EQ(turns[0][i].applied_step_rad, turns[1][i].applied_step_rad) << i;
  }
  ASSERT_GT(angles[0].size(), 2000U);
  ASSERT_EQ(angles[0].size(), angles[1].size());
  for (std::size_t i = 0; i < angles[0].size(); ++i) {
    ASSERT_EQ(angles[0][i].uncompensated_rad, angles[1][i].uncompensated_rad) << i;
    ASSERT_EQ(angles[0][i].compensated_rad, angles[1][i].compensated_rad) << i;
  }
  EXPECT_EQ(one.unmapped_events(), three.unmapped_events());
  // Each gyro's events, as the compensator counts them on either path (the session's figure).
  EXPECT_GT(gyro_events[2], 100000U);
  EXPECT_EQ(one.gyro_events(), gyro_events);
  EXPECT_EQ(three.gyro_events(), gyro_events);
}

namespace {
struct FitLog final : EdgeFitLog {
  std::vector<EdgeFit> fits;
  void on_fit(const EdgeFit& f) override { fits.push_back(f); }
};
struct FitFeed final : EdgeFitFeed {
  std::vector<EdgeFit> fits;
  std::size_t next = 0;
  const EdgeFit* peek() override { return next < fits.size() ? &fits[next] : nullptr; }
  void pop() override { ++next; }
};

struct EdgeRun {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  std::vector<std::uint64_t> from_feed;
  std::vector<std::optional<double>> feed_ended_s;
};

/// Two gyros through a compensator with the edges' angle and `kind`, each gyro's fits from
/// feeds[g] and/or into logs[g] (null: none).
EdgeRun run_edges(const VirtualCardConfig& cfg, EstimatorKind kind, std::vector<FitFeed>* feeds,
                  std::vector<FitLog>* logs) {
  VirtualCard source(cfg);
  std::vector<GyroCompensatorConfig> configs(cfg.gyros.size());
  for (std::size_t g = 0; g < configs.size(); ++g) {
    configs[g].k_fringes_per_rad = cfg.gyros[g].k_fringes_per_rad();
    configs[g].dither_freq_hz = cfg.gyros[g].dither_freq_hz;
    configs[g].angle_source = AngleSource::edges;
    configs[g].estimator.kind = kind;
  }
  Compensator c(source.info().channels, source.info().clock, configs);
  for (std::size_t g = 0; g < configs.size(); ++g) {
    c.use_edge_fits(g, feeds != nullptr ? &(*feeds)[g] : nullptr, logs != nullptr ? &(*logs)[g] : nullptr);
  }
  EdgeRun r;
  EventBlock block;
  for (std::size_t i = 0; source.read(block); ++i) {
    if (i == 5) {  // a gap: the strippers reset, the feed must follow them through it
      const std::size_t half = block.events.size() / 2;
      block.gaps.push_back(StreamGap{block.events[half].tick, block.events[half + 100].tick});
      block.events.erase(block.events.begin() + static_cast<std::ptrdiff_t>(half),
                         block.events.begin() + static_cast<std::ptrdiff_t>(half + 100));
    }
    c.process(block);
    c.take(r.turns, r.angles);
  }
  c.finish();
  c.take(r.turns, r.angles);
  for (std::size_t g = 0; g < configs.size(); ++g) {
    r.from_feed.push_back(c.gyro(g).edge_fits_from_feed());
    r.feed_ended_s.push_back(c.gyro(g).edge_feed_ended_s());
  }
  return r;
}

void expect_same_output(const EdgeRun& a, const EdgeRun& b) {
  ASSERT_EQ(a.turns.size(), b.turns.size());
  for (std::size_t i = 0; i < a.turns.size(); ++i) {
    ASSERT_EQ(a.turns[i].time_s, b.turns[i].time_s) << i;
    ASSERT_EQ(a.turns[i].applied_step_rad, b.turns[i].applied_step_rad) << i;
  }
  ASSERT_EQ(a.angles.size(), b.angles.size());
  for (std::size_t i = 0; i < a.angles.size(); ++i) {
    ASSERT_EQ(a.angles[i].gyro, b.angles[i].gyro) << i;
    ASSERT_EQ(a.angles[i].time_s, b.angles[i].time_s) << i;
    ASSERT_EQ(a.angles[i].uncompensated_rad, b.angles[i].uncompensated_rad) << i;
    ASSERT_EQ(a.angles[i].compensated_rad, b.angles[i].compensated_rad) << i;
    ASSERT_EQ(a.angles[i].after_reset, b.angles[i].after_reset) << i;
  }
}
}  // namespace

TEST(Compensator, EdgeFitsOfOneEstimatorGiveAnotherEstimatorsAngleBitForBit) {
  // The fits logged under the joint estimator, fed to the model: every sample as the model's
  // own fits give it, though every applied step differs; a feed cut short or wrong from some
  // window on is left there and the rest fitted afresh, to the same output.
  VirtualCardConfig cfg = card(1.5);
  cfg.block_s = 0.05;
  cfg.gyros = std::vector<GyroParams>(2);
  cfg.gyros[1].lockin_deg_per_s = 0.07;
  cfg.gyros[1].dither_freq_hz = 430.0;
  std::vector<FitLog> logs(2);
  const EdgeRun joint = run_edges(cfg, EstimatorKind::joint, nullptr, &logs);
  const EdgeRun model = run_edges(cfg, EstimatorKind::model, nullptr, nullptr);
  ASSERT_GT(model.angles.size(), 2000U);
  ASSERT_NE(joint.angles[1000].compensated_rad, model.angles[1000].compensated_rad);
  std::vector<FitFeed> feeds(2);
  for (std::size_t g = 0; g < 2; ++g) {
    feeds[g].fits = logs[g].fits;
    EXPECT_GT(logs[g].fits.size(), 1000U) << g;
    EXPECT_TRUE(std::any_of(logs[g].fits.begin(), logs[g].fits.end(),
                            [](const EdgeFit& f) { return f.outcome == EdgeFit::Outcome::sample && f.runs == 3; }));
  }
  const EdgeRun fed = run_edges(cfg, EstimatorKind::model, &feeds, nullptr);
  expect_same_output(model, fed);
  for (std::size_t g = 0; g < 2; ++g) {
    EXPECT_EQ(fed.from_feed[g], logs[g].fits.size()) << g;
    EXPECT_FALSE(fed.feed_ended_s[g]) << g;
  }
  // Gyro 0's feed stops halfway, gyro 1's goes wrong at its 700th window.
  std::vector<FitFeed> partial(2);
  partial[0].fits.assign(logs[0].fits.begin(), logs[0].fits.begin() + 500);
  partial[1].fits = logs[1].fits;
  partial[1].fits[700].crossings += 1;
  const EdgeRun refitted = run_edges(cfg, EstimatorKind::model, &partial, nullptr);
  expect_same_output(model, refitted);
  EXPECT_EQ(refitted.from_feed[0], 500U);
  EXPECT_EQ(refitted.from_feed[1], 700U);
  ASSERT_TRUE(refitted.feed_ended_s[0] && refitted.feed_ended_s[1]);
  EXPECT_NEAR(*refitted.feed_ended_s[1], logs[1].fits[700].centre_s, 1e-3);
}

TEST(Compensator, AllanAgreesWithTruth) {
  // Item 7 on a shorter run (30 s; the paper study uses 100 s): the Allan-based ARW, which is
  // all a real gyro offers, against the truth-based random walk.
  const SessionRun r = run(card(30.0), EstimatorKind::model);
  const TruthComparison t = compare_with_truth(r.turns, r.truth, r.k, 400.0);
  const double steady = learning_end_s(r.turns);
  const AllanResult unc = allan_of_angles(r.angles, r.k, false, steady);
  const AllanResult comp = allan_of_angles(r.angles, r.k, true, steady);
  EXPECT_NEAR(unc.noise.arw / t.rw_uncompensated_rad_per_rt_s, 1.0, 0.20);
  EXPECT_NEAR(comp.noise.arw / t.rw_compensated_rad_per_rt_s, 1.0, 0.30);
  EXPECT_NEAR(unc.tau0_s, 1.0 / 800.0, 1e-9);
}

namespace {

/// The first-order model with one memory and no consistency check (the model before the
/// bank, harmonics and check): what each new case is measured against.
calib::EstimatorSection first_order_model() {
  calib::EstimatorSection e;
  e.kind = EstimatorKind::model;
  e.harmonics = 1;
  e.adaptive_memory = false;
  e.consistency_check = false;
  return e;
}

calib::EstimatorSection estimator(EstimatorKind kind) {
  calib::EstimatorSection e;
  e.kind = kind;
  return e;
}

}  // namespace

TEST(Compensator, FollowsAWarmingGyro) {
  // β moves 5 rad (1 rad/s at first) and Ω_L rises 30 % with a 5 s time constant.
  VirtualCardConfig c = card(20.0);
  c.gyros[0].beta_warmup_rad = 5.0;
  c.gyros[0].lockin_warmup = 0.3;
  c.gyros[0].warmup_time_s = 5.0;
  const double tracking = ratio(run_with(c, estimator(EstimatorKind::model)));
  const double one_memory = ratio(run_with(c, first_order_model()));
  RecordProperty("tracking", std::to_string(tracking));
  RecordProperty("one_memory", std::to_string(one_memory));
  EXPECT_GT(tracking, 15.0);
  EXPECT_GT(tracking, 3.0 * one_memory);
}

TEST(Compensator, LearnsTheHarmonicsOfTheLockin) {
  VirtualCardConfig c = card(10.0);
  c.gyros[0].lockin_harmonics = {{2, 0.3, 0.7}, {3, 0.15, 1.9}};
  const double harmonic = ratio(run_with(c, estimator(EstimatorKind::model)));
  const double first_order = ratio(run_with(c, first_order_model()));
  RecordProperty("harmonic", std::to_string(harmonic));
  RecordProperty("first_order", std::to_string(first_order));
  // 23.0× against 4.4× (10 s); 9.2× before the fits took the second harmonic's ripple
  // once the model carried harmonics (they under-read its step: h₂ learned 0.23 for 0.30).
  EXPECT_GT(harmonic, 15.0);
  EXPECT_GT(harmonic, 3.0 * first_order);
}

TEST(Compensator, StepsBackToTheFitsWhenNoMemoryCanFollowTheGyro) {
  // β walks 10 rad/√s: no model follows it. The check sees it, says so in every turnaround
  // record, and the result is the joint fit's (within 10 %), not the lost model's.
  VirtualCardConfig c = card(10.0);
  c.gyros[0].beta_walk_rad_per_rt_s = 10.0;
  const SessionRun checked = run_with(c, estimator(EstimatorKind::model));
  const SessionRun joint = run_with(c, estimator(EstimatorKind::joint));
  calib::EstimatorSection unchecked = estimator(EstimatorKind::model);
  unchecked.consistency_check = false;
  const double lost = ratio(run_with(c, unchecked));
  std::size_t disagreed = 0;
  for (const TurnaroundRecord& t : checked.turns) {
    disagreed += t.model_health == ModelHealth::blended || t.model_health == ModelHealth::fallback ? 1U : 0U;
  }
  RecordProperty("checked", std::to_string(ratio(checked)));
  RecordProperty("joint", std::to_string(ratio(joint)));
  RecordProperty("unchecked", std::to_string(lost));
  EXPECT_GT(disagreed, checked.turns.size() * 8 / 10);
  EXPECT_GT(ratio(checked), 0.9 * ratio(joint));
  EXPECT_GT(ratio(checked), 2.0 * lost);
}

TEST(Compensator, MeasuresAnOffNominalDither) {
  // The gyro dithers at 415 Hz; the compensator is told 400 Hz: it measures 415 Hz, fits
  // with it and keeps the model's reduction.
  VirtualCardConfig c = card(10.0);
  c.gyros[0].dither_detune_hz = 15.0;
  session::SessionConfig cfg = session_config(c, estimator(EstimatorKind::model));
  session::Session s(cfg);
  const session::SessionSummary summary = s.run();
  const session::CompensationFigures& f = summary.gyros.at(0).compensations.at(0);
  ASSERT_TRUE(f.dither_freq_measured_hz && f.dither_peak_rate_measured_rad_per_s);
  EXPECT_NEAR(*f.dither_freq_measured_hz, 415.0, 0.01);
  EXPECT_EQ(f.dither_freq_nominal_hz, 400.0);
  EXPECT_NEAR(rad_per_s_to_deg_per_s(*f.dither_peak_rate_measured_rad_per_s), 100.0, 1.0);
  ASSERT_TRUE(f.rw_ratio());
  EXPECT_GT(*f.rw_ratio(), 15.0);
  ASSERT_TRUE(f.model_health);
  EXPECT_EQ(f.model_health->verdict(), "consistent");
}

TEST(Compensator, AutoTakesTheAngleFromTheEdgesOnACoarseCard) {
  // A 407 Hz dither on a 20 MHz card: the pick-off's stamps round by up to 50 ns, a sawtooth
  // with its fundamental at frac(20e6/407)·407 ≈ 20 Hz that no fit over neighbouring periods
  // averages; the pick-off's angle read the compensated Allan ARW 4.4× its truth (30 s). The
  // angle from the edges does not carry the pick-off's stamps, and the pick-offs still teach
  // the level pattern that the fits use. Since the noise terms must describe the curve they
  // are read from, the pick-off's gives no ARW at all (χ² ≫ its degrees of freedom).
  VirtualCardConfig c = card(20.0, 20e6);
  c.gyros[0].dither_detune_hz = 7.0;
  c.gyros[0].detector.quadrature_error_rad = 0.1;
  std::array<session::CompensationFigures, 2> runs;
  for (const AngleSource a : {AngleSource::automatic, AngleSource::pickoff}) {
    session::SessionConfig cfg = session_config(c, estimator(EstimatorKind::model));
    cfg.angle_source = a;
    session::Session s(cfg);
    runs[a == AngleSource::automatic ? 0 : 1] = s.run().gyros.at(0).compensations.at(0);
  }
  const session::CompensationFigures& edges = runs[0];
  const session::CompensationFigures& pickoff = runs[1];
  EXPECT_EQ(edges.angle_source, AngleSource::edges);
  ASSERT_TRUE(edges.arw_allan_rad_per_rt_s(true) && edges.rw_true_rad_per_rt_s(true));
  const double edges_over_truth = *edges.arw_allan_rad_per_rt_s(true) / *edges.rw_true_rad_per_rt_s(true);
  RecordProperty("edges_over_truth", std::to_string(edges_over_truth));
  EXPECT_NEAR(edges_over_truth, 1.0, 0.15);
  const session::Figure by_pickoff = pickoff.arw_allan_rad_per_rt_s(true);
  EXPECT_FALSE(by_pickoff) << *by_pickoff / *pickoff.rw_true_rad_per_rt_s(true) << " of the truth";
  EXPECT_NE(by_pickoff.why_not.find("not white angle noise"), std::string::npos) << by_pickoff.why_not;
  // The quadrature error, learned at the pick-offs, reached the fits either way.
  ASSERT_TRUE(edges.readout);
  EXPECT_NEAR(edges.readout->quadrature_error_rad, 0.1, 2e-3);
  EXPECT_NEAR(*edges.rw_ratio() / *pickoff.rw_ratio(), 1.0, 0.02);
}

TEST(Compensator, PickoffAngleAveragesTheTicksRoundingOfADetunedDither) {
  // A 415 Hz dither on a 100 MHz card: 120 481.93 ticks a half period, so the rounding of the
  // pick-off's stamps walks through the tick from one crossing to the next and the angle
  // samples carry it (the beat at ≈ 1e6 rad/s times a few ns). The same session with and
  // without the fit over neighbouring periods: the short-τ Allan deviation, which the
  // rounding dominates, drops; the long-τ, the random walk's, stays.
  VirtualCardConfig c = card(10.0);
  c.gyros[0].dither_detune_hz = 15.0;
  std::vector<session::CompensationFigures> runs;
  for (const int periods : {0, 8}) {
    session::SessionConfig cfg = session_config(c, estimator(EstimatorKind::model));
    cfg.angle_source = AngleSource::pickoff;
    cfg.pickoff_fit_periods = periods;
    session::Session s(cfg);
    runs.push_back(s.run().gyros.at(0).compensations.at(0));
  }
  const session::CompensationFigures& stamped = runs[0];
  const session::CompensationFigures& fitted = runs[1];
  EXPECT_EQ(stamped.pickoff_times_fitted + stamped.pickoff_times_kept, 0U);
  EXPECT_EQ(fitted.pickoff_times_fitted, fitted.angle_samples);
  EXPECT_EQ(fitted.pickoff_times_kept, 0U);
  ASSERT_EQ(fitted.angle_samples, stamped.angle_samples);
  const auto& a = stamped.allan_compensated.curve;
  const auto& b = fitted.allan_compensated.curve;
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 10U);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(b[i].oadev, 0.85 * a[i].oadev) << "compensated, tau " << a[i].tau_s << " s";
  }
  const auto& ua = stamped.allan_uncompensated.curve;
  const auto& ub = fitted.allan_uncompensated.curve;
  for (std::size_t i = 5; i < ua.size(); ++i) {
    EXPECT_NEAR(ub[i].oadev / ua[i].oadev, 1.0, 0.02) << "uncompensated, tau " << ua[i].tau_s << " s";
  }
}

TEST(Compensator, TimeTaggerTimingKeepsTheModelsReduction) {
  // Picosecond timestamps with 20 ps RMS jitter instead of a card clock.
  VirtualCardConfig c = card(10.0, 1e12);
  c.jitter_s = 20e-12;
  EXPECT_GT(ratio(run_with(c, estimator(EstimatorKind::model))), 15.0);
}

TEST(Compensator, TakesTheComparatorsHysteresisOutOfTheSteps) {
  // 5 % hysteresis: each comparator switches late in the direction of travel, so every
  // turnaround shows an apparent step of ±0.1 rad that the lock-in model cannot take; left
  // in, the model's check blended it in and the model kept 1.24× (30 s).
  VirtualCardConfig c = card(10.0);
  c.gyros[0].detector.hysteresis = 0.05;
  session::Session s(session_config(c, estimator(EstimatorKind::model)));
  const session::CompensationFigures f = s.run().gyros.at(0).compensations.at(0);
  ASSERT_TRUE(f.rw_ratio() && f.model_health && f.model_health->comparator_step_rad);
  RecordProperty("model", std::to_string(*f.rw_ratio()));
  EXPECT_GT(*f.rw_ratio(), 15.0);
  // 2·asin(h) at a phase maximum (measured 0.1000), said in the summary.
  EXPECT_NEAR(*f.model_health->comparator_step_rad, 2.0 * std::asin(0.05), 0.005);
  EXPECT_TRUE(f.model_health->comparator_step_taken_out);
  // Clean comparators: nothing stands clear of the noise, nothing is taken out.
  session::Session clean(session_config(card(10.0), estimator(EstimatorKind::model)));
  const session::CompensationFigures g = clean.run().gyros.at(0).compensations.at(0);
  ASSERT_TRUE(g.model_health);
  EXPECT_FALSE(g.model_health->comparator_step_taken_out);
}

TEST(Compensator, FitsTheComparatorsOffsets) {
  // Comparators that switch at 5 % and −3 % of the amplitude: every crossing of A moves by
  // ±0.05 rad, of B by ∓0.03, in a fixed pattern over the levels. Unfitted, the joint fits
  // took it for ripple and step: the model kept 14.8× here and fell to 3.2× over 30 s;
  // fitted, 23.4× here and 24.3× over 30 s (20.4× and 23.0× before their prior).
  VirtualCardConfig c = card(10.0);
  c.gyros[0].detector.offset_a = 0.05;
  c.gyros[0].detector.offset_b = -0.03;
  const double model = ratio(run_with(c, estimator(EstimatorKind::model)));
  RecordProperty("model", std::to_string(model));
  EXPECT_GT(model, 18.0);
}

TEST(Compensator, AllanAgreesWithTruthThroughOffsetsAndAQuadratureError) {
  // B 0.2 rad out of quadrature, A switching at +5 % and B at −3 % of the amplitude. Each
  // pick-off sample is ψ between the two crossings around it; with the levels where the
  // decoder says, that sample was off by an amount set by where in the fringe it fell, and
  // the compensated Allan ARW read 0.00120 deg/√h against a true 0.00031 (30 s, quadrature
  // error alone); the joint fits, whose offset unknowns cannot take a quadrature error, took
  // the model from 22× to 10×. With the level pattern learned at the pick-offs taken out of
  // the samples, and its quadrature part out of the fits: the ARW within 1 % of the truth,
  // the model at 21× (23.3× with the offsets as here, 30 s; 12.4× before).
  VirtualCardConfig c = card(20.0);
  c.gyros[0].detector.quadrature_error_rad = 0.2;
  c.gyros[0].detector.offset_a = 0.05;
  c.gyros[0].detector.offset_b = -0.03;
  const SessionRun r = run(c, EstimatorKind::model);
  const TruthComparison t = compare_with_truth(r.turns, r.truth, r.k, 400.0);
  const double steady = learning_end_s(r.turns);
  const AllanResult unc = allan_of_angles(r.angles, r.k, false, steady);
  const AllanResult comp = allan_of_angles(r.angles, r.k, true, steady);
  const double model = t.rw_uncompensated_rad_per_rt_s / t.rw_compensated_rad_per_rt_s;
  RecordProperty("model", std::to_string(model));
  RecordProperty("arw_over_truth", std::to_string(comp.noise.arw / t.rw_compensated_rad_per_rt_s));
  EXPECT_GT(model, 15.0);
  EXPECT_NEAR(unc.noise.arw / t.rw_uncompensated_rad_per_rt_s, 1.0, 0.10);
  EXPECT_NEAR(comp.noise.arw / t.rw_compensated_rad_per_rt_s, 1.0, 0.20);
}

TEST(Compensator, AllanAgreesWithTruthThroughLostEdges) {
  // Comparators with 3 % hysteresis switch late in the direction of motion, so the rising
  // and falling pick-offs' samples sit ±0.035 rad apart, and an A edge is lost every 0.25 s
  // (a chattering comparator and a time tagger's dead time do it). Each lost edge resets the
  // decoder and leaves out the angle's interval across it; when the series took up again on
  // the other direction's sample, each reset left a step of that 0.07 rad in the phase for
  // good, a random walk of its own: here the Allan ARW read 6.5× the truth, and 1.5× with
  // noisy detectors and 2 ns of jitter (30 s, 54 resets). It resumes on the same direction's
  // sample: 1.00×.
  VirtualCardConfig c = card(20.0);
  c.gyros[0].detector.hysteresis = 0.03;
  const SessionRun r = run_pickoff(c, EstimatorKind::model, [](EventBlock& b, std::size_t i) {
    constexpr std::size_t kBlocksBetweenLosses = 25;
    if (i % kBlocksBetweenLosses != kBlocksBetweenLosses - 1) return;
    // Blocks start on a turnaround (10 ms is 4 dither periods); three eighths of the way
    // through the block's edges is where the beat is fast and no turnaround's fit is near.
    const auto from = b.events.begin() + static_cast<std::ptrdiff_t>(b.events.size() * 3 / 8);
    const auto a_edge = std::find_if(from, b.events.end(), [](const CrossingEvent& e) { return e.channel == 0; });
    if (a_edge != b.events.end()) b.events.erase(a_edge);
  });
  // The angle has no interval across a reset, so the turnaround inside it, which no fit
  // could see whole, is in neither the Allan curve nor this truth.
  std::vector<TurnaroundTruth> kept;
  std::size_t next = 0;
  for (const TurnaroundTruth& tt : r.truth) {
    while (next < r.angles.size() && r.angles[next].time_s < tt.time_s) ++next;
    if (next > 0 && next < r.angles.size() && r.angles[next].after_reset) continue;
    kept.push_back(tt);
  }
  const TruthComparison t = compare_with_truth(r.turns, kept, r.k, 400.0);
  const double steady = learning_end_s(r.turns);
  const AllanResult comp = allan_of_angles(r.angles, r.k, true, steady);
  RecordProperty("resets", std::to_string(r.counters.resets));
  RecordProperty("arw_over_truth", std::to_string(comp.noise.arw / t.rw_compensated_rad_per_rt_s));
  EXPECT_GE(r.counters.resets, 70U);
  EXPECT_NEAR(comp.noise.arw / t.rw_compensated_rad_per_rt_s, 1.0, 0.15);
}

TEST(Compensator, AllanAgreesWithTruthThroughTimingJitter) {
  // 1 ns of jitter on a 100 MHz card, 400 Hz dither (a whole number of ticks a period): the
  // pick-off's rounding is noise, not a walk, and smoothing it over ±8 periods made an error
  // shared by neighbouring samples that the noise-term fit read as random walk (the
  // compensated Allan ARW 1.25× the truth here, 1.29× over 30 s). The stamps are kept: 0.90×.
  // The joint estimator's walk: the model's, since its ripple terms are exact near the
  // vertex, is ≈ 10× smaller, below what a 20-s Allan curve separates from this white noise
  // (0.76× the truth); what is tested is the angle's reading, not the estimator.
  VirtualCardConfig c = card(20.0);
  c.jitter_s = 1e-9;
  const SessionRun r = run_pickoff(c, EstimatorKind::joint);
  const TruthComparison t = compare_with_truth(r.turns, r.truth, r.k, 400.0);
  const AllanResult comp = allan_of_angles(r.angles, r.k, true, learning_end_s(r.turns));
  RecordProperty("arw_over_truth", std::to_string(comp.noise.arw / t.rw_compensated_rad_per_rt_s));
  EXPECT_NEAR(comp.noise.arw / t.rw_compensated_rad_per_rt_s, 1.0, 0.15);
}

TEST(Compensator, FoldsTheChatterOfComparatorsWithoutHysteresis) {
  // 1 % detector noise and no hysteresis: the comparators toggle at every slow crossing
  // (a fifth of the crossings come as runs of 3 or more). Fitted as they came, the model
  // kept 1.3× over 30 s (and 0.1× at 3 % noise); with the runs folded, 10.2× (4.7×).
  VirtualCardConfig c = card(10.0);
  c.gyros[0].detector.noise_rms = 0.01;
  const SessionRun r = run(c, EstimatorKind::model);
  const double model = ratio(r);
  RecordProperty("model", std::to_string(model));
  EXPECT_GT(r.counters.chatter_folded, 10000U);
  EXPECT_GT(model, 6.0);
}

TEST(Compensator, NoisyComparatorsNeverMakeItWorseThanUncompensated) {
  // 3 % detector noise with 5 % hysteresis: a few turnarounds still chatter, and the joint
  // fits' steps are lost in the noise (the design's confusion of the step with s³ amplifies
  // 0.02 rad of phase noise per crossing to 0.1 rad: the joint estimator alone makes the
  // random walk ≈ 8× worse). The model with its check must stay better than no correction
  // and than the joint fit (4.4× at 30 s; 1.2× before the hysteresis's apparent step was
  // taken out, 3.0× with the comparators' offsets fitted without their prior).
  VirtualCardConfig c = card(10.0);
  c.gyros[0].detector.noise_rms = 0.03;
  c.gyros[0].detector.hysteresis = 0.05;
  const double model = ratio(run_with(c, estimator(EstimatorKind::model)));
  const double joint = ratio(run_with(c, estimator(EstimatorKind::joint)));
  RecordProperty("model", std::to_string(model));
  RecordProperty("joint", std::to_string(joint));
  EXPECT_GT(model, 1.0);
  EXPECT_GT(model, joint);
  // The offsets' prior holds their noisy estimates near zero: 3.79× here, 2.71× without it
  // (kOffsetPrior_rad made huge). One realisation of a heavy-tailed figure: over seeds 1–12
  // this case gives 1.27–4.85×, and the prior helped on each, by 1.13–2.52×.
  EXPECT_GT(model, 3.2);
}

namespace {

struct Outputs {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  CompensatorCounters counters;
  std::array<double, kMaxLevelsPerFringe> level_error_rad{};  ///< the level pattern at the end
  double quadrature_error_rad = 0.0;                           ///< and its quadrature part
};

/// One gyro's edges of the virtual card through a GyroCompensator, either one at a time
/// (on_edge) or a block's at a time (on_edges); every `drop_every`-th A edge dropped (a lost
/// edge; 0: none).
Outputs feed_gyro(const VirtualCardConfig& card_config, bool in_bulk, int capture_crossings = 0,
                  std::uint64_t drop_every = 997) {
  VirtualCard card(card_config);
  const ChannelMap& map = card.info().channels;
  GyroCompensatorConfig config;
  config.k_fringes_per_rad = card_config.gyros[0].k_fringes_per_rad();
  config.pickoff_smoothing.tick_s = card.info().clock.tick_s();
  config.capture_crossings = capture_crossings;
  GyroCompensator comp(0, config);
  Outputs out;
  EventBlock block;
  std::vector<Tick> ticks;
  std::vector<EdgeCode> codes;
  std::uint64_t a_edges = 0;
  while (card.read(block)) {
    ticks.clear();
    codes.clear();
    for (const CrossingEvent& e : block.events) {
      const auto route = map.route(e.channel);
      if (!route || route->gyro != 0) continue;
      if (route->role == SignalRole::a && drop_every > 0 && ++a_edges % drop_every == 0) continue;
      ticks.push_back(e.tick);
      codes.push_back(edge_code(route->role, e.edge));
    }
    const EdgeLane lane{ticks, codes, card.info().clock.tick_s()};
    if (in_bulk) {
      comp.on_edges(lane);
    } else {
      for (std::size_t i = 0; i < lane.size(); ++i) comp.on_edge(lane.time_s(i), role_of(codes[i]), edge_of(codes[i]));
    }
    comp.take(out.turns, out.angles);
  }
  comp.finish();
  comp.take(out.turns, out.angles);
  out.counters = comp.counters();
  out.level_error_rad = comp.level_pattern().errors_rad();
  out.quadrature_error_rad = comp.level_pattern().quadrature_error_rad();
  return out;
}

/// The turnarounds and angle samples of both feeds, bit for bit.
void expect_same_outputs(const Outputs& one, const Outputs& bulk) {
  ASSERT_EQ(one.turns.size(), bulk.turns.size());
  for (std::size_t i = 0; i < one.turns.size(); ++i) {
    EXPECT_EQ(one.turns[i].time_s, bulk.turns[i].time_s);
    EXPECT_EQ(one.turns[i].fit_step_rad, bulk.turns[i].fit_step_rad);
    EXPECT_EQ(one.turns[i].applied_step_rad, bulk.turns[i].applied_step_rad);
  }
  ASSERT_EQ(one.angles.size(), bulk.angles.size());
  for (std::size_t i = 0; i < one.angles.size(); ++i) {
    EXPECT_EQ(one.angles[i].time_s, bulk.angles[i].time_s);
    EXPECT_EQ(one.angles[i].compensated_rad, bulk.angles[i].compensated_rad);
  }
}

}  // namespace

TEST(GyroCompensator, EdgesInBulkGiveWhatEdgeByEdgeGives) {
  // on_edges decodes the plain crossings in a loop of its own and hands the rest (pick-offs,
  // reversals, lost edges, the crossings that close a turnaround or resolve a pick-off,
  // chatter) to on_edge: the output must be the same, bit for bit. Chattering comparators
  // (1 % noise, no hysteresis) and a lost edge every 997 A edges exercise the hand-overs.
  VirtualCardConfig c = card(1.0);
  c.gyros[0].detector.noise_rms = 0.01;
  const Outputs one = feed_gyro(c, false);
  const Outputs bulk = feed_gyro(c, true);
  EXPECT_GT(one.counters.resets, 100U);
  EXPECT_GT(one.counters.chatter_folded, 1000U);
  EXPECT_GT(one.turns.size(), 700U);
  EXPECT_EQ(one.counters.edges, bulk.counters.edges);
  EXPECT_EQ(one.counters.resets, bulk.counters.resets);
  EXPECT_EQ(one.counters.chatter_folded, bulk.counters.chatter_folded);
  expect_same_outputs(one, bulk);
}

TEST(GyroCompensator, LearnsWhereTheDetectorsComparatorsSwitch) {
  // The virtual detector: A = sin ψ + o_a, B = cos(ψ + q) + o_b. A switches at ψ = −asin o_a
  // (level 0 of a fringe) and π + asin o_a (level 2), B at π/2 + asin o_b − q (1) and
  // 3π/2 − asin o_b − q (3); less their mean (−q/2), which no timing shows.
  VirtualCardConfig c = card(2.0);
  const double oa = 0.05;
  const double ob = -0.03;
  const double q = 0.1;
  c.gyros[0].detector.offset_a = oa;
  c.gyros[0].detector.offset_b = ob;
  c.gyros[0].detector.quadrature_error_rad = q;
  const Outputs out = feed_gyro(c, true, 0, 0);
  const std::array<double, 4> want{-std::asin(oa) + 0.5 * q, std::asin(ob) - 0.5 * q, std::asin(oa) + 0.5 * q,
                                   -std::asin(ob) - 0.5 * q};
  for (std::size_t m = 0; m < 4; ++m) EXPECT_NEAR(out.level_error_rad[m], want[m], 2e-4) << "level " << m;
  EXPECT_NEAR(out.quadrature_error_rad, q, 4e-4);
  // Clean comparators: nothing to take out.
  const Outputs clean = feed_gyro(card(2.0), true, 0, 0);
  for (std::size_t m = 0; m < 4; ++m) EXPECT_NEAR(clean.level_error_rad[m], 0.0, 2e-4) << "level " << m;
}

TEST(GyroCompensator, CleanEdgesInBulkGiveWhatEdgeByEdgeGives) {
  // The common case: clean comparators, where nearly every crossing takes the bulk loop.
  const Outputs one = feed_gyro(card(1.0), false);
  const Outputs bulk = feed_gyro(card(1.0), true);
  EXPECT_EQ(one.counters.edges, bulk.counters.edges);
  EXPECT_EQ(one.counters.chatter_folded, 0U);
  expect_same_outputs(one, bulk);
}

TEST(GyroCompensator, LongWindowsInBulkGiveWhatEdgeByEdgeGives) {
  // A window of 200 crossings a side (a capture for calibration) keeps each turnaround open
  // past the next pick-off, and the bulk loop stores only the last window() crossings of a
  // stretch: every fit and pick-off must still read the crossings edge-by-edge stores.
  constexpr int kCapture = 200;
  const Outputs one = feed_gyro(card(1.0), false, kCapture);
  const Outputs bulk = feed_gyro(card(1.0), true, kCapture);
  EXPECT_GT(one.turns.size(), 700U);
  EXPECT_GT(one.angles.size(), 700U);
  expect_same_outputs(one, bulk);
}

namespace {

/// One gyro's events copied onto `copies` gyros of one card (gyro g on channels 3g … 3g+2,
/// each event repeated for every copy), through the card-wide Compensator.
std::vector<std::vector<TurnaroundRecord>> copies_through_compensator(std::size_t copies) {
  VirtualCard source(card(0.5));
  const CardClock clock = source.info().clock;
  GyroCompensatorConfig config;
  config.k_fringes_per_rad = VirtualCardConfig{}.gyros[0].k_fringes_per_rad();
  Compensator comp(ChannelMap::sequential(copies, true), clock, std::vector<GyroCompensatorConfig>(copies, config));
  EventBlock block;
  EventBlock copied;
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  while (source.read(block)) {
    copied.events.clear();
    copied.gaps = block.gaps;
    for (const CrossingEvent& e : block.events) {
      for (std::size_t g = 0; g < copies; ++g) {
        copied.events.push_back(CrossingEvent{e.tick, static_cast<ChannelId>(e.channel + 3 * g), e.edge});
      }
    }
    comp.process(copied);
  }
  comp.finish();
  comp.take(turns, angles);
  std::vector<std::vector<TurnaroundRecord>> by_gyro(copies);
  for (const TurnaroundRecord& t : turns) by_gyro[t.gyro].push_back(t);
  return by_gyro;
}

}  // namespace

TEST(Compensator, EveryGyroOfACardGetsItsOwnEdges) {
  // The dispatch has three forms (one gyro; a few, lanes' ends in local arrays; more): each
  // must hand every gyro exactly its edges, in order, so copies of one gyro give its figures.
  const auto one = copies_through_compensator(1);
  ASSERT_GT(one[0].size(), 300U);
  for (const std::size_t copies : {std::size_t{3}, std::size_t{10}}) {
    const auto many = copies_through_compensator(copies);
    for (std::size_t g = 0; g < copies; ++g) {
      ASSERT_EQ(many[g].size(), one[0].size()) << copies << " gyros, gyro " << g;
      for (std::size_t i = 0; i < one[0].size(); ++i) {
        EXPECT_EQ(many[g][i].time_s, one[0][i].time_s);
        EXPECT_EQ(many[g][i].applied_step_rad, one[0][i].applied_step_rad);
      }
    }
  }
}
