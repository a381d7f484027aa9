// SPDX-License-Identifier: GPL-3.0-or-later
// The edge-fit cache through sessions: a recording and a replay leave their fits beside the
// file, the next replay takes them, and every result is what fitting every window gives —
// under another estimator, after a replay that stopped early, and never from a file that
// changed.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "rlgc/session/result_collector.hpp"
#include "rlgc/session/session.hpp"
#include "support/fresh_dir.hpp"

using namespace rlgc;
using namespace rlgc::session;

namespace {

std::filesystem::path fresh_dir(const std::string& name) { return test::fresh_dir("rlgc_test_edge_fit_cache_" + name); }

/// Two virtual gyros, 6 s (or duration_s), recorded.
std::string record(const std::filesystem::path& dir, double duration_s = 6.0) {
  SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = Pacing::max;
  c.source.simulator.gyros = std::vector<sim::GyroParams>(2);
  c.source.simulator.gyros[1].lockin_deg_per_s = 0.07;
  c.duration_s = duration_s;
  c.arw_refresh_s = 0.0;
  c.recording.enabled = true;
  c.recording.path = (dir / "two.rlg").string();
  Session s(c);
  (void)s.run();
  return c.recording.path;
}

struct Replayed {
  std::vector<std::vector<AngleSample>> angles;  // per gyro
  SessionSummary summary;
  [[nodiscard]] std::uint64_t from_cache() const {
    std::uint64_t n = 0;
    for (const GyroSummary& g : summary.gyros) n += g.compensations.at(0).edge_angle_from_cache;
    return n;
  }
  [[nodiscard]] std::uint64_t windows() const {
    std::uint64_t n = 0;
    for (const GyroSummary& g : summary.gyros) {
      n += g.compensations.at(0).edge_angle_windows + g.compensations.at(0).edge_angle_dropped;
    }
    return n;
  }
  [[nodiscard]] bool noted(const std::string& what) const {
    return std::any_of(summary.notes.begin(), summary.notes.end(),
                       [&](const std::string& n) { return n.find(what) != std::string::npos; });
  }
};

Replayed replay(const std::string& file, bool cache, EstimatorKind kind = EstimatorKind::model, double duration_s = 0.0) {
  SessionConfig c;
  c.source.spec = "replay:" + file;
  c.arw_refresh_s = 0.0;
  c.edge_fit_cache = cache;
  c.duration_s = duration_s;
  c.overrides.estimator.kind = kind;
  Session s(c);
  auto collected = std::make_shared<ResultCollector>();
  s.subscribe(collected);
  Replayed r;
  r.summary = s.run();
  for (std::size_t g = 0; g < 2; ++g) r.angles.push_back(collected->results()[0][g].angles);
  return r;
}

void expect_same_angles(const Replayed& a, const Replayed& b) {
  for (std::size_t g = 0; g < 2; ++g) {
    ASSERT_EQ(a.angles[g].size(), b.angles[g].size()) << g;
    for (std::size_t i = 0; i < a.angles[g].size(); ++i) {
      ASSERT_EQ(a.angles[g][i].time_s, b.angles[g][i].time_s) << g << " " << i;
      ASSERT_EQ(a.angles[g][i].uncompensated_rad, b.angles[g][i].uncompensated_rad) << g << " " << i;
      ASSERT_EQ(a.angles[g][i].compensated_rad, b.angles[g][i].compensated_rad) << g << " " << i;
    }
  }
  const auto& ca = a.summary.gyros[0].compensations[0];
  const auto& cb = b.summary.gyros[0].compensations[0];
  const Figure arw_a = ca.arw_allan_rad_per_rt_s(true);
  const Figure arw_b = cb.arw_allan_rad_per_rt_s(true);
  ASSERT_TRUE(arw_a && arw_b);
  EXPECT_EQ(*arw_a, *arw_b);
}

}  // namespace

TEST(EdgeFitCache, ARecordingComesWithItsFitsAndItsFirstReplayTakesThem) {
  const auto dir = fresh_dir("recording");
  const std::string file = record(dir);
  const auto cache_dir = std::filesystem::path(file + ".edge-fits");
  ASSERT_TRUE(std::filesystem::exists(cache_dir / "gyro-0.efit") && std::filesystem::exists(cache_dir / "gyro-1.efit"));
  const Replayed fitted = replay(file, false);
  ASSERT_GT(fitted.angles[0].size(), 4000U);
  EXPECT_EQ(fitted.from_cache(), 0U);
  const Replayed first = replay(file, true);
  EXPECT_EQ(first.from_cache(), first.windows());
  EXPECT_TRUE(first.noted("from the cache"));
  expect_same_angles(fitted, first);
}

TEST(EdgeFitCache, TheNextReplayTakesTheFitsAndGivesTheSameAngle) {
  const auto dir = fresh_dir("next");
  const std::string file = record(dir);
  const auto cache_dir = std::filesystem::path(file + ".edge-fits");
  std::filesystem::remove_all(cache_dir);
  const Replayed fitted = replay(file, false);
  EXPECT_FALSE(std::filesystem::exists(cache_dir));  // switched off: nothing written
  EXPECT_EQ(fitted.from_cache(), 0U);

  const Replayed first = replay(file, true);
  EXPECT_EQ(first.from_cache(), 0U);
  EXPECT_TRUE(first.noted("windows cached beside the file"));
  EXPECT_TRUE(std::filesystem::exists(cache_dir / "gyro-0.efit") && std::filesystem::exists(cache_dir / "gyro-1.efit"));
  expect_same_angles(fitted, first);

  const Replayed second = replay(file, true);
  EXPECT_EQ(second.from_cache(), second.windows());
  EXPECT_TRUE(second.noted("from the cache"));
  expect_same_angles(fitted, second);

  // Another estimator applies other steps: its angle from the same fits is its own.
  const Replayed joint_fitted = replay(file, false, EstimatorKind::joint);
  const Replayed joint_cached = replay(file, true, EstimatorKind::joint);
  EXPECT_EQ(joint_cached.from_cache(), joint_cached.windows());
  ASSERT_NE(joint_fitted.angles[0][3000].compensated_rad, fitted.angles[0][3000].compensated_rad);
  expect_same_angles(joint_fitted, joint_cached);
}

TEST(EdgeFitCache, AReplayThatStoppedEarlyLeavesAPrefixTheNextOneCompletes) {
  const auto dir = fresh_dir("prefix");
  const std::string file = record(dir);
  std::filesystem::remove_all(file + ".edge-fits");
  const Replayed fitted = replay(file, false);
  const Replayed early = replay(file, true, EstimatorKind::model, 2.0);
  EXPECT_GT(early.windows(), 0U);
  const Replayed rest = replay(file, true);
  EXPECT_GT(rest.from_cache(), 0U);
  EXPECT_LT(rest.from_cache(), rest.windows());
  expect_same_angles(fitted, rest);
  // That replay wrote the whole: the next takes every window.
  const Replayed whole = replay(file, true);
  EXPECT_EQ(whole.from_cache(), whole.windows());
  // A shorter replay after it keeps the whole cache.
  (void)replay(file, true, EstimatorKind::model, 1.0);
  EXPECT_EQ(replay(file, true).from_cache(), whole.windows());
}

TEST(EdgeFitCache, AFileThatChangedIsFittedAfresh) {
  const auto dir = fresh_dir("changed");
  const std::string file = record(dir);
  (void)replay(file, true);
  std::filesystem::last_write_time(file, std::filesystem::last_write_time(file) + std::chrono::seconds(5));
  const Replayed after = replay(file, true);
  EXPECT_EQ(after.from_cache(), 0U);
  EXPECT_TRUE(after.noted("made from another version of the file"));
  expect_same_angles(replay(file, false), after);
}

TEST(EdgeFitCache, AReadOnlyDirectoryIsLeftAsItIs) {
  // A directory whose mode grants no write (a shared set of recordings) gets no cache, even
  // from root, whom the kernel would let write there; the replay fits and says why.
  const auto dir = fresh_dir("read_only");
  const std::string file = record(dir);
  const auto cache_dir = std::filesystem::path(file + ".edge-fits");
  std::filesystem::remove_all(cache_dir);
  const Replayed fitted = replay(file, false);
  using std::filesystem::perms;
  std::filesystem::permissions(dir, perms::owner_read | perms::owner_exec | perms::group_read | perms::group_exec |
                                        perms::others_read | perms::others_exec);
  const Replayed cached = replay(file, true);
  std::filesystem::permissions(dir, perms::owner_all, std::filesystem::perm_options::add);
  EXPECT_FALSE(std::filesystem::exists(cache_dir));
  EXPECT_TRUE(cached.noted("is read-only"));
  EXPECT_EQ(cached.from_cache(), 0U);
  expect_same_angles(fitted, cached);
}

TEST(EdgeFitCache, AReplayThatFitsNothingLeavesNothing) {
  // 30 ms of card: too few turnarounds for the dither's frequency, no window is fitted, and
  // neither the recording nor its replay leaves a cache (or its directory) beside the file.
  const auto dir = fresh_dir("nothing");
  const std::string file = record(dir, 0.03);
  const auto cache_dir = std::filesystem::path(file + ".edge-fits");
  EXPECT_FALSE(std::filesystem::exists(cache_dir));
  const Replayed brief = replay(file, true);
  EXPECT_GT(brief.summary.events, 10000U);
  EXPECT_EQ(brief.windows(), 0U);
  EXPECT_FALSE(std::filesystem::exists(cache_dir));
  EXPECT_FALSE(brief.noted("windows cached"));
  // A recording long enough to fit leaves its cache as before.
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(record(dir, 1.0) + ".edge-fits") / "gyro-0.efit"));
}
