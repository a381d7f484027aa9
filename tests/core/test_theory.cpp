// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

using namespace rlgc;

namespace {
constexpr double kL28_m = 0.28;
const double kLockin = deg_per_s_to_rad_per_s(0.05);
const double kDither = deg_per_s_to_rad_per_s(100.0);
}  // namespace

TEST(Theory, ScaleFactorOfTheReferenceTriangle) {
  // methods.md §1: 28 cm triangle → K ≈ 85 155 fringes/rad, ≈ 2.42 arcsec per fringe.
  const double k = scale_factor_fringes_per_rad(CavityShape::triangle, kL28_m, kHeNeWavelength_m);
  EXPECT_NEAR(k, 85155.0, 1.0);
  EXPECT_NEAR(kArcsecPerRad / k, 2.42, 0.005);
}

TEST(Theory, AreasOfTriangleAndSquare) {
  EXPECT_NEAR(cavity_area_m2(CavityShape::triangle, 0.3), std::sqrt(3.0) * 0.09 / 36.0, 1e-15);
  EXPECT_NEAR(cavity_area_m2(CavityShape::square, 0.4), 0.01, 1e-15);
  // A square of the same perimeter encloses more area, so its K is larger.
  EXPECT_GT(scale_factor_fringes_per_rad(CavityShape::square, 0.3, kHeNeWavelength_m),
            scale_factor_fringes_per_rad(CavityShape::triangle, 0.3, kHeNeWavelength_m));
}

TEST(Theory, Eq5AndEq6ReferenceValues) {
  // methods.md §2: RW_d ≈ 0.0031 deg/√h, peak turnaround error ≈ 0.024 rad.
  const double rw = dither_random_walk_rad_per_rt_s(kLockin, CavityShape::triangle, kL28_m, kDither,
                                                    kHeNeWavelength_m);
  EXPECT_NEAR(rad_per_rt_s_to_deg_per_rt_h(rw), 0.0031, 0.00005);
  const double err = max_turnaround_error_rad(kLockin, CavityShape::triangle, kL28_m, kDither, 400.0,
                                              kHeNeWavelength_m);
  EXPECT_NEAR(err, 0.024, 0.0005);
}

TEST(Theory, FresnelStepPeaksAtEq5) {
  const double k = scale_factor_fringes_per_rad(CavityShape::triangle, kL28_m, kHeNeWavelength_m);
  const double a = turnaround_curvature_rad_per_s2(k, kDither, 400.0);
  double peak = 0.0;
  for (int i = 0; i < 3600; ++i) {
    const double psi_v = kTwoPi * i / 3600.0;
    peak = std::max(peak, std::abs(fresnel_turnaround_step_rad(k, kLockin, 0.0, psi_v, a, true)));
  }
  EXPECT_NEAR(peak, max_turnaround_error_rad(kLockin, CavityShape::triangle, kL28_m, kDither, 400.0,
                                             kHeNeWavelength_m), 1e-6);
  // Sign convention: + π/4 at a minimum, − π/4 at a maximum.
  EXPECT_NEAR(fresnel_turnaround_step_rad(k, kLockin, 0.0, kPi / 4.0, a, false), 0.0, 1e-12);
  EXPECT_LT(fresnel_turnaround_step_rad(k, kLockin, 0.0, kPi / 4.0, a, true), 0.0);
}

TEST(Theory, RmsFresnelStepGivesEq6) {
  // Uniform vertex phase: RMS step/(2πK)·√(2 f_d) must be eq. 6 exactly.
  const double k = scale_factor_fringes_per_rad(CavityShape::triangle, kL28_m, kHeNeWavelength_m);
  const double a = turnaround_curvature_rad_per_s2(k, kDither, 400.0);
  double sum_sq = 0.0;
  constexpr int kN = 10000;
  for (int i = 0; i < kN; ++i) {
    const double s = fresnel_turnaround_step_rad(k, kLockin, 0.3, kTwoPi * i / kN, a, i % 2 == 0);
    sum_sq += s * s;
  }
  const double rw = std::sqrt(sum_sq / kN) / (kTwoPi * k) * std::sqrt(800.0);
  EXPECT_NEAR(rw, dither_random_walk_rad_per_rt_s(kLockin, CavityShape::triangle, kL28_m, kDither,
                                                  kHeNeWavelength_m), 1e-12);
}

TEST(Theory, Eq4LockinScalesAsInverseArea) {
  const double small = lockin_from_scatter_rad_per_s(1e-6, 0.5e-3, CavityShape::triangle, 0.14,
                                                     kHeNeWavelength_m);
  const double large = lockin_from_scatter_rad_per_s(1e-6, 0.5e-3, CavityShape::triangle, 0.28,
                                                     kHeNeWavelength_m);
  EXPECT_NEAR(small / large, 4.0, 1e-9);
  // √r_sc dependence.
  EXPECT_NEAR(lockin_from_scatter_rad_per_s(4e-6, 0.5e-3, CavityShape::triangle, 0.28,
                                            kHeNeWavelength_m) / large, 2.0, 1e-9);
}

TEST(Theory, AlignmentTimeOfThePaper) {
  // methods.md §6: 0.005 deg/√h, 1 mil, 37° → T ≈ 650 s ("about 10 minutes").
  const double rw = deg_per_rt_h_to_rad_per_rt_s(0.005);
  const double lat = deg_to_rad(37.0);
  const double t = alignment_time_s(rw, kMil_rad, lat);
  EXPECT_NEAR(t, 650.0, 5.0);
  EXPECT_NEAR(alignment_error_from_rw_rad(rw, t, lat), kMil_rad, 1e-12);
  // Halving RW quarters T.
  EXPECT_NEAR(alignment_time_s(rw / 2.0, kMil_rad, lat), t / 4.0, 1e-9);
  // A 0.01 deg/h bias at 37°: 0.01/(15.041·cos 37°) rad = 8.325e-4 rad = 0.848 mil.
  EXPECT_NEAR(alignment_error_from_bias_rad(deg_per_h_to_rad_per_s(0.01), lat) / kMil_rad, 0.848, 0.001);
}

TEST(Theory, ParseShape) {
  EXPECT_EQ(parse_cavity_shape("triangle"), CavityShape::triangle);
  EXPECT_EQ(parse_cavity_shape("square"), CavityShape::square);
  EXPECT_FALSE(parse_cavity_shape("hexagon"));
}
