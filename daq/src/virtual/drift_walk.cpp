// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/drift_walk.hpp"

#include <algorithm>
#include <cmath>

#include "counter_normal.hpp"

namespace rlgc::sim {
namespace {
/// A drift is a gentle process: no single knot jumps by more than this many σ.
constexpr double kTruncateSigma = 6.0;
}  // namespace

DriftWalk::DriftWalk(double sigma_per_rt_s, std::uint64_t seed)
    : step_(sigma_per_rt_s * std::sqrt(kDriftKnot_s)), seed_(seed) {
  restart();
}

void DriftWalk::restart() const {
  base_ = 0;
  knots_[0] = 0.0;
  knots_[1] = step_ * detail::normal_from_counter(seed_, 1, kTruncateSigma);
  knots_[2] = knots_[1] + step_ * detail::normal_from_counter(seed_, 2, kTruncateSigma);
}

void DriftWalk::advance() const {
  ++base_;
  knots_[0] = knots_[1];
  knots_[1] = knots_[2];
  knots_[2] = knots_[1] + step_ * detail::normal_from_counter(seed_, base_ + 2, kTruncateSigma);
}

double DriftWalk::at(double t_s) const {
  if (step_ == 0.0) return 0.0;
  const double knots = std::max(t_s, 0.0) / kDriftKnot_s;
  const auto j = static_cast<std::int64_t>(std::floor(knots));
  if (j < base_) restart();
  while (j > base_ + 1) advance();
  const std::size_t i = j == base_ ? 0 : 1;
  const double u = knots - static_cast<double>(j);
  return knots_[i] + u * (knots_[i + 1] - knots_[i]);
}

}  // namespace rlgc::sim
