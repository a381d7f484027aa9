#include "rlgc/core/compensator/lockin_model.hpp"

#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {
/// Initial inverse information: vague against the data (regressors are ≈ 5e-5 s, so the
/// information of one turnaround is ≈ 2.5e-9: 1e-16 shrinks θ by < 1e-7 after 100 of them).
constexpr double kPriorVariance = 1e16;
}  // namespace

LockinModel::LockinModel(double k_fringes_per_rad, double forgetting)
    : k_(k_fringes_per_rad), lambda_(forgetting), p_{{{kPriorVariance, 0.0}, {0.0, kPriorVariance}}} {}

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
  // Standard RLS: k = P·x/(λ + xᵀP·x); θ += k·(y − θᵀx); P = (P − k·xᵀP)/λ.
  const double px0 = p_[0][0] * x[0] + p_[0][1] * x[1];
  const double px1 = p_[1][0] * x[0] + p_[1][1] * x[1];
  const double denom = lambda_ + x[0] * px0 + x[1] * px1;
  const double k0 = px0 / denom;
  const double k1 = px1 / denom;
  const double err = measured_step_rad - predict(x);
  theta_[0] += k0 * err;
  theta_[1] += k1 * err;
  // xᵀP = (px0, px1) since P is symmetric.
  p_[0][0] = (p_[0][0] - k0 * px0) / lambda_;
  p_[0][1] = (p_[0][1] - k0 * px1) / lambda_;
  p_[1][0] = (p_[1][0] - k1 * px0) / lambda_;
  p_[1][1] = (p_[1][1] - k1 * px1) / lambda_;
  ++samples_;
}

double LockinModel::lockin_rad_per_s() const {
  return std::hypot(theta_[0], theta_[1]) / (kTwoPi * k_);
}

double LockinModel::beta_rad() const { return std::atan2(-theta_[1], -theta_[0]); }

}  // namespace rlgc
