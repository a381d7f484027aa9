// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/lockin_model.hpp"

#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc {
LockinModel::LockinModel(double k_fringes_per_rad, double forgetting)
    : k_(k_fringes_per_rad), lambda_(forgetting) {}

std::array<double, 2> LockinModel::regressors(double vertex_phase_rad, double curvature_rad_per_s2,
                                              bool phase_minimum) {
  const double scale = std::sqrt(kTwoPi / curvature_rad_per_s2);
  const double arg = vertex_phase_rad + (phase_minimum ? kPi / 4.0 : -kPi / 4.0);
  return {scale * std::sin(arg), scale * std::cos(arg)};
}

double LockinModel::predict(const std::array<double, 2>& x) const {
  return theta_[0] * x[0] + theta_[1] * x[1];
}

void LockinModel::update(const std::array<double, 2>& x, double measured_step_rad) {
  info_00_ = lambda_ * info_00_ + x[0] * x[0];
  info_01_ = lambda_ * info_01_ + x[0] * x[1];
  info_11_ = lambda_ * info_11_ + x[1] * x[1];
  moment_[0] = lambda_ * moment_[0] + x[0] * measured_step_rad;
  moment_[1] = lambda_ * moment_[1] + x[1] * measured_step_rad;
  ++samples_;
  // Solve the 2×2 normal equations once they are well posed (two independent directions).
  const double det = info_00_ * info_11_ - info_01_ * info_01_;
  constexpr double kWellPosed = 1e-9;  // relative to the squared trace
  const double trace = info_00_ + info_11_;
  if (!(det > kWellPosed * trace * trace)) return;
  theta_[0] = (info_11_ * moment_[0] - info_01_ * moment_[1]) / det;
  theta_[1] = (info_00_ * moment_[1] - info_01_ * moment_[0]) / det;
}

double LockinModel::lockin_rad_per_s() const {
  return std::hypot(theta_[0], theta_[1]) / (kTwoPi * k_);
}

double LockinModel::beta_rad() const { return std::atan2(-theta_[1], -theta_[0]); }

}  // namespace rlgc
