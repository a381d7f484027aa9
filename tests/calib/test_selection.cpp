// SPDX-License-Identifier: GPL-3.0-or-later
// The calibration's choice among scored settings (select_one_standard_error): what it takes
// for a score, and what it does with a walk the record bounds but cannot resolve.
#include <gtest/gtest.h>

#include <vector>

#include "rlgc/calib/sweep.hpp"

namespace rlgc::calib {
namespace {

Candidate joint(int fit) {
  Candidate c;
  c.kind = EstimatorKind::joint;
  c.fit = fit;
  return c;
}

Candidate model(int fit) {
  Candidate c;
  c.kind = EstimatorKind::model;
  c.fit = fit;
  return c;
}

/// A resolved score: N with a ±20 % interval.
Score resolved(double arw) {
  Score s;
  s.ok = true;
  s.arw.ok = true;
  s.arw.arw = arw;
  s.arw.standard_error = 0.1 * arw;
  s.arw.lo = 0.8 * arw;
  s.arw.hi = 1.2 * arw;
  return s;
}

/// No τ^-½ term above the angle's white noise, N below `upper` (95 %).
Score bounded(double upper) {
  Score s;
  s.arw.below_resolution = true;
  s.arw.upper = upper;
  return s;
}

TEST(Selection, TheSimplestWithinOneStandardErrorOfTheBest) {
  const std::vector<Candidate> c{joint(8), joint(6), model(12)};
  const std::vector<Score> s{resolved(1.0e-3), resolved(1.05e-3), resolved(0.5e-3)};
  EXPECT_EQ(select_one_standard_error(c, s, model(12)), 2U);
  const std::vector<Score> close{resolved(1.0e-3), resolved(1.05e-3), resolved(0.98e-3)};
  EXPECT_EQ(select_one_standard_error(c, close, model(12)), 1U);  // joint fit 6: smaller window
}

TEST(Selection, AWalkBoundedBelowEveryResolvedOneWinsOverThem) {
  // The independent simulator's resonator dither, 120 s, the edges' angle: the model's walk
  // hidden under the white noise below 7.9e-4 deg/√h; the joint fit's resolved at 1.7e-3; a
  // model window "fitted" at 5e-5 with an interval of 2.8e23–2.8e23, which ranks nothing.
  // The rule had taken the joint fit (the garbage score's standard error let every setting
  // within one of it); now the bounded model, the preferred one among the bounded.
  const std::vector<Candidate> c{joint(6), model(13), model(12), model(10)};
  Score garbage = resolved(5.1e-5);
  garbage.arw.lo = 2.8e23;
  garbage.arw.hi = 2.8e23;
  garbage.arw.standard_error = 1e23;
  const std::vector<Score> s{resolved(1.7e-3), garbage, bounded(7.9e-4), bounded(7.0e-4)};
  EXPECT_EQ(select_one_standard_error(c, s, model(12)), 2U);
  // Not the preferred: the lowest bound.
  EXPECT_EQ(select_one_standard_error(c, s, model(20)), 3U);
  // A bound above the resolved walk proves nothing: the resolved one stands.
  const std::vector<Score> loose{resolved(1.7e-3), garbage, bounded(2.5e-3), bounded(3.0e-3)};
  EXPECT_EQ(select_one_standard_error(c, loose, model(12)), 0U);
}

TEST(Selection, WhereNothingIsResolvedEveryFittedScoreCounts) {
  const std::vector<Candidate> c{joint(6), model(12)};
  Score wide = resolved(2e-4);
  wide.arw.hi = 1e-2;  // 50× its estimate
  const std::vector<Score> s{Score{}, wide};
  EXPECT_EQ(select_one_standard_error(c, s, joint(6)), 1U);
  const std::vector<Score> nothing{Score{}, Score{}};
  EXPECT_EQ(select_one_standard_error(c, nothing, joint(6)), c.size());
}

}  // namespace
}  // namespace rlgc::calib
