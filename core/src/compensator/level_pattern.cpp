// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/level_pattern.hpp"

#include <cmath>

#include "rlgc/core/fixed_cholesky.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

/// The cubic's four coefficients come first, then the pattern's.
constexpr int kPolynomial = 4;

/// The pattern's basis over a fringe's levels m = 0 … P−1: zero-mean and orthogonal, so the
/// mean phase (which the polynomial's p0 takes) is left out. Quadrature: cos(mπ/2) and
/// sin(mπ/2) are A's and B's offsets, cos(mπ) B's levels against A's (the quadrature error).
double basis(int levels, int j, int m) {
  if (levels == 2) return m == 0 ? 1.0 : -1.0;
  constexpr std::array<std::array<double, 4>, 3> kQuadrature{{
      {1.0, 0.0, -1.0, 0.0},
      {0.0, 1.0, 0.0, -1.0},
      {1.0, -1.0, 1.0, -1.0},
  }};
  return kQuadrature[static_cast<std::size_t>(j)][static_cast<std::size_t>(m)];
}

/// One pick-off's fit; false where its normal equations are singular.
template <int K>
bool fit_pattern(std::span<const Crossing> c, double time_s, double step_rad, int levels,
                 std::array<double, LevelPattern::kMaxLevels - 1>& coefficient) {
  using Matrix = typename FixedCholesky<K>::Matrix;
  using Vector = typename FixedCholesky<K>::Vector;
  const double spacing_s = (c.back().time_s - c.front().time_s) / static_cast<double>(c.size() - 1);
  Matrix ata = Matrix::Zero();
  Vector atb = Vector::Zero();
  for (const Crossing& k : c) {
    const double u = (k.time_s - time_s) / spacing_s;
    Vector row;
    row(0) = 1.0;
    row(1) = u;
    row(2) = u * u;
    row(3) = u * u * u;
    const int m = level_in_fringe(k.level, levels);
    for (int j = 0; j < K - kPolynomial; ++j) row(kPolynomial + j) = basis(levels, j, m);
    // Relative to the first level: ψ's magnitude would cost the fit its digits.
    const double y = static_cast<double>(k.level - c.front().level) * step_rad;
    ata.template selfadjointView<Eigen::Lower>().rankUpdate(row);
    atb += row * y;
  }
  const FixedCholesky<K> chol(ata);
  if (!chol.ok()) return false;
  const Vector x = chol.solve(atb);
  for (int j = 0; j < K - kPolynomial; ++j) coefficient[static_cast<std::size_t>(j)] = x(kPolynomial + j);
  return true;
}

}  // namespace

LevelPattern::LevelPattern(double phase_step_rad)
    : step_rad_(phase_step_rad), levels_(static_cast<int>(std::lround(kTwoPi / phase_step_rad))) {}

bool LevelPattern::clean_stretch(std::span<const Crossing> around, double time_s) {
  const std::size_t n = around.size();
  const auto side = static_cast<std::size_t>(kSideCrossings);
  if (n < 2 * side) return false;
  std::size_t before = 0;
  while (before < n && around[before].time_s < time_s) ++before;
  if (before < side || n - before < side) return false;
  const std::int64_t direction = around[1].level - around[0].level;
  if (direction != 1 && direction != -1) return false;
  for (std::size_t k = 1; k < n; ++k) {
    if (around[k].level - around[k - 1].level != direction || !(around[k].time_s > around[k - 1].time_s)) return false;
  }
  return true;
}

bool LevelPattern::add(std::span<const Crossing> around, double time_s) {
  if ((levels_ != 2 && levels_ != kMaxLevels) || !clean_stretch(around, time_s)) return false;
  std::array<double, kMaxLevels - 1> one{};
  const bool ok = levels_ == 2 ? fit_pattern<kPolynomial + 1>(around, time_s, step_rad_, levels_, one)
                               : fit_pattern<kPolynomial + kMaxLevels - 1>(around, time_s, step_rad_, levels_, one);
  if (!ok) return false;
  ++fits_;
  const double weight = 1.0 / std::min(static_cast<double>(fits_), kMemory_samples);
  for (std::size_t j = 0; j < coefficient_.size(); ++j) coefficient_[j] += weight * (one[j] - coefficient_[j]);
  update_errors();
  return true;
}

std::optional<LevelPattern::BeatAt> LevelPattern::beat_at(std::span<const Crossing> around, double time_s) const {
  if (!clean_stretch(around, time_s)) return std::nullopt;
  using Chol = FixedCholesky<kPolynomial>;
  const double spacing_s = (around.back().time_s - around.front().time_s) / static_cast<double>(around.size() - 1);
  const std::int64_t origin = around.front().level;
  Chol::Matrix ata = Chol::Matrix::Zero();
  Chol::Vector atb = Chol::Vector::Zero();
  for (const Crossing& k : around) {
    const double u = (k.time_s - time_s) / spacing_s;
    const Chol::Vector row(1.0, u, u * u, u * u * u);
    // Relative to the first level, as in the pattern's fit.
    const double y = static_cast<double>(k.level - origin) * step_rad_ + error_rad(k.level);
    ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
    atb += row * y;
  }
  const Chol chol(ata);
  if (!chol.ok()) return std::nullopt;
  const Chol::Vector p = chol.solve(atb);
  return BeatAt{static_cast<double>(origin) * step_rad_ + p(0), p(1) / spacing_s};
}

std::optional<LevelPattern::Readout> LevelPattern::readout() const {
  if (fits_ < kMinFits) return std::nullopt;
  const std::array<double, kMaxLevels>& d = error_rad_;
  Readout r;
  if (levels_ == 2) {
    r.offset_a = std::sin(0.5 * (d[1] - d[0]));
    return r;
  }
  r.quadrature_error_rad = quadrature_error_rad();
  r.offset_a = std::sin(0.5 * (d[2] - d[0]));
  r.offset_b = std::sin(0.5 * (d[1] - d[3]));
  return r;
}

void LevelPattern::update_errors() {
  // The fit's levels are ψ less δ: δ(m) = −Σ g_j·b_j(m).
  for (int m = 0; m < levels_; ++m) {
    double sum = 0.0;
    for (int j = 0; j < levels_ - 1; ++j) sum += coefficient_[static_cast<std::size_t>(j)] * basis(levels_, j, m);
    error_rad_[static_cast<std::size_t>(m)] = -sum;
  }
}

}  // namespace rlgc
