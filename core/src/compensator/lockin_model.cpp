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

void LockinModel::warm_start(double lockin_rad_per_s, double beta_rad, double weight_turnarounds,
                             double curvature_rad_per_s2) {
  // θ = −2πK·Ω_L·(cos β, sin β); a turnaround's regressors have E[x·xᵀ] = (π/a)·I over a
  // uniform vertex phase, so W of them carry W·(π/a)·I of information.
  theta_[0] = -kTwoPi * k_ * lockin_rad_per_s * std::cos(beta_rad);
  theta_[1] = -kTwoPi * k_ * lockin_rad_per_s * std::sin(beta_rad);
  const double info = weight_turnarounds * kPi / curvature_rad_per_s2;
  info_00_ = info;
  info_01_ = 0.0;
  info_11_ = info;
  moment_[0] = info * theta_[0];
  moment_[1] = info * theta_[1];
  prior_turnarounds_ = static_cast<std::uint64_t>(std::max(weight_turnarounds, 1.0));
}

double LockinModel::lockin_rad_per_s() const {
  return std::hypot(theta_[0], theta_[1]) / (kTwoPi * k_);
}

double LockinModel::beta_rad() const { return std::atan2(-theta_[1], -theta_[0]); }

}  // namespace rlgc
