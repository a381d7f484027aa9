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

/// One pick-off's normal equations (lower triangles), from moments: the cubic's columns are
/// powers of u and the pattern's depend only on the level's place in the fringe, so each
/// crossing adds its powers of u (and y times them) to its place's sums, and the matrix is
/// assembled from those once. (A rank-one update per crossing, Eigen's or written out, kept
/// 28 sums in memory per crossing: ≈ 600 ns a pick-off, a third of the paper estimator's
/// per-event path.)
template <int K>
struct PickoffSystem {
  Eigen::Matrix<double, K, K> ata;
  Eigen::Matrix<double, K, 1> atb;
};

template <int K>
PickoffSystem<K> normal_equations(std::span<const Crossing> c, double time_s, double spacing_s, double step_rad) {
  constexpr int kLevels = K - kPolynomial + 1;
  static_assert(kLevels == 2 || kLevels == 4, "a fringe has 2 or 4 levels");
  constexpr int kPowers = 2 * kPolynomial - 1;  // u⁰ … u⁶
  std::array<std::array<double, kPowers>, kLevels> u_sums{};
  std::array<std::array<double, kPolynomial>, kLevels> yu_sums{};
  const double inv_spacing = 1.0 / spacing_s;
  const std::int64_t origin = c.front().level;
  for (const Crossing& k : c) {
    const double u = (k.time_s - time_s) * inv_spacing;
    const double u2 = u * u;
    const double u3 = u2 * u;
    const auto m = static_cast<std::size_t>(level_in_fringe(k.level, kLevels));
    std::array<double, kPowers>& s = u_sums[m];
    s[0] += 1.0;
    s[1] += u;
    s[2] += u2;
    s[3] += u3;
    s[4] += u2 * u2;
    s[5] += u2 * u3;
    s[6] += u3 * u3;
    // Relative to the first level: ψ's magnitude would cost the fit its digits.
    const double y = static_cast<double>(k.level - origin) * step_rad;
    std::array<double, kPolynomial>& t = yu_sums[m];
    t[0] += y;
    t[1] += y * u;
    t[2] += y * u2;
    t[3] += y * u3;
  }
  PickoffSystem<K> sys;
  sys.ata.setZero();
  sys.atb.setZero();
  for (std::size_t m = 0; m < kLevels; ++m) {
    const auto place = static_cast<int>(m);
    for (int a = 0; a < kPolynomial; ++a) {
      for (int b = 0; b <= a; ++b) sys.ata(a, b) += u_sums[m][static_cast<std::size_t>(a + b)];
      sys.atb(a) += yu_sums[m][static_cast<std::size_t>(a)];
    }
    for (int j = 0; j < K - kPolynomial; ++j) {
      const double bj = basis(kLevels, j, place);
      for (int a = 0; a < kPolynomial; ++a) sys.ata(kPolynomial + j, a) += bj * u_sums[m][static_cast<std::size_t>(a)];
      for (int i = 0; i <= j; ++i) sys.ata(kPolynomial + j, kPolynomial + i) += bj * basis(kLevels, i, place) * u_sums[m][0];
      sys.atb(kPolynomial + j) += bj * yu_sums[m][0];
    }
  }
  return sys;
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

std::optional<LevelPattern::BeatAt> LevelPattern::add(std::span<const Crossing> around, double time_s) {
  if (!clean_stretch(around, time_s)) return std::nullopt;
  if (levels_ == 2) return learn<kPolynomial + 1>(around, time_s);
  if (levels_ == kMaxLevels) return learn<kPolynomial + kMaxLevels - 1>(around, time_s);
  return std::nullopt;
}

template <int K>
std::optional<LevelPattern::BeatAt> LevelPattern::learn(std::span<const Crossing> around, double time_s) {
  const double spacing_s = (around.back().time_s - around.front().time_s) / static_cast<double>(around.size() - 1);
  const PickoffSystem<K> sys = normal_equations<K>(around, time_s, spacing_s, step_rad_);
  constexpr int kPattern = K - kPolynomial;
  // Every kFitEvery-th pick-off also fits the pattern (its full solve is most of the cost;
  // the detector's pattern does not change from one pick-off to the next).
  if (pickoffs_++ % kFitEvery == 0) {
    const FixedCholesky<K> chol(sys.ata);
    if (chol.ok()) {
      const Eigen::Matrix<double, K, 1> x = chol.solve(sys.atb);
      ++fits_;
      const double weight = 1.0 / std::min(static_cast<double>(fits_), kMemory_fits);
      for (int j = 0; j < kPattern; ++j) {
        double& c = coefficient_[static_cast<std::size_t>(j)];
        c += weight * (x(kPolynomial + j) - c);
      }
      update_errors();
    }
  }
  // ψ at the pick-off from the cubic alone, the pattern as now learned taken out of the levels
  // (none until kMinFits): the cubic's block of the same equations, its right side less the
  // pattern's share.
  using Chol = FixedCholesky<kPolynomial>;
  Chol::Matrix app = sys.ata.template topLeftCorner<kPolynomial, kPolynomial>();
  Chol::Vector bp = sys.atb.template head<kPolynomial>();
  if (learned()) {
    for (int a = 0; a < kPolynomial; ++a) {
      for (int j = 0; j < kPattern; ++j) bp(a) -= sys.ata(kPolynomial + j, a) * coefficient_[static_cast<std::size_t>(j)];
    }
  }
  const Chol cubic(app);
  if (!cubic.ok()) return std::nullopt;
  const Chol::Vector p = cubic.solve(bp);
  return BeatAt{static_cast<double>(around.front().level) * step_rad_ + p(0), p(1) / spacing_s};
}

std::optional<LevelPattern::Readout> LevelPattern::readout() const {
  if (!learned()) return std::nullopt;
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
