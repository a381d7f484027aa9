// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/theory.hpp"

#include <cmath>
#include <numbers>

#include "rlgc/core/units.hpp"

namespace rlgc {

std::optional<CavityShape> parse_cavity_shape(std::string_view name) {
  if (name == "triangle") return CavityShape::triangle;
  if (name == "square") return CavityShape::square;
  return std::nullopt;
}

std::string_view to_string(CavityShape shape) {
  return shape == CavityShape::triangle ? "triangle" : "square";
}

double cavity_area_m2(CavityShape shape, double perimeter_m) {
  const double l2 = perimeter_m * perimeter_m;
  switch (shape) {
    case CavityShape::triangle: return std::numbers::sqrt3 * l2 / 36.0;
    case CavityShape::square: return l2 / 16.0;
  }
  return 0.0;
}

double scale_factor_fringes_per_rad(CavityShape shape, double perimeter_m, double wavelength_m) {
  return 4.0 * cavity_area_m2(shape, perimeter_m) / (wavelength_m * perimeter_m);
}

double lockin_from_scatter_rad_per_s(double scatter_fraction, double beam_diameter_m,
                                     CavityShape shape, double perimeter_m,
                                     double wavelength_m) {
  const double area = cavity_area_m2(shape, perimeter_m);
  return kSpeedOfLight_m_per_s * wavelength_m * wavelength_m * std::sqrt(scatter_fraction) /
         (32.0 * std::numbers::sqrt2 * kPi * beam_diameter_m * area);
}

double max_turnaround_error_rad(double lockin_rad_per_s, CavityShape shape, double perimeter_m,
                                double dither_peak_rate_rad_per_s, double dither_freq_hz,
                                double wavelength_m) {
  const double area = cavity_area_m2(shape, perimeter_m);
  return lockin_rad_per_s * std::sqrt(8.0 * kPi * area /
                                      (wavelength_m * perimeter_m * dither_peak_rate_rad_per_s *
                                       dither_freq_hz));
}

double dither_random_walk_rad_per_rt_s(double lockin_rad_per_s, CavityShape shape,
                                       double perimeter_m, double dither_peak_rate_rad_per_s,
                                       double wavelength_m) {
  const double area = cavity_area_m2(shape, perimeter_m);
  return lockin_rad_per_s *
         std::sqrt(wavelength_m * perimeter_m / (8.0 * kPi * area * dither_peak_rate_rad_per_s));
}

double turnaround_curvature_rad_per_s2(double k_fringes_per_rad,
                                       double dither_peak_rate_rad_per_s, double dither_freq_hz) {
  return kTwoPi * k_fringes_per_rad * dither_peak_rate_rad_per_s * kTwoPi * dither_freq_hz;
}

double fresnel_turnaround_step_rad(double k_fringes_per_rad, double lockin_rad_per_s,
                                   double beta_rad, double vertex_phase_rad,
                                   double curvature_rad_per_s2, bool phase_minimum) {
  const double quarter = phase_minimum ? kPi / 4.0 : -kPi / 4.0;
  return -kTwoPi * k_fringes_per_rad * lockin_rad_per_s *
         std::sqrt(kTwoPi / curvature_rad_per_s2) * std::sin(vertex_phase_rad + beta_rad + quarter);
}

double earth_rate_vertical_rad_per_s(double latitude_rad) {
  return kEarthRate_rad_per_s * std::sin(latitude_rad);
}

double alignment_error_from_bias_rad(double bias_rad_per_s, double latitude_rad) {
  return bias_rad_per_s / (kEarthRate_rad_per_s * std::cos(latitude_rad));
}

double alignment_error_from_rw_rad(double rw_rad_per_rt_s, double align_time_s,
                                   double latitude_rad) {
  return rw_rad_per_rt_s / (std::sqrt(align_time_s) * kEarthRate_rad_per_s * std::cos(latitude_rad));
}

double alignment_time_s(double rw_rad_per_rt_s, double accuracy_rad, double latitude_rad) {
  const double x = rw_rad_per_rt_s / (accuracy_rad * kEarthRate_rad_per_s * std::cos(latitude_rad));
  return x * x;
}

}  // namespace rlgc
