// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A least-squares quadratic y ≈ c₀ + c₁·x + c₂·x² from its moments Σxᵏ (k ≤ 4) and Σxᵏ·y
// (k ≤ 2), summed as scalars and solved by the fixed-size L·D·Lᵀ: the paper estimator's two
// sides of a turnaround and the pick-off smoother's fit of its stamped times over
// neighbouring periods. (Eigen's outer products per point and its pivoting LDLT were ≈ 15 %
// of the paper estimator's per-event path, perf of bench_compensator.)
#include <array>
#include <optional>

#include <Eigen/Core>

#include "rlgc/core/fixed_cholesky.hpp"

namespace rlgc {

struct QuadraticMoments {
  std::array<double, 5> x_powers{};    // Σxᵏ
  std::array<double, 3> y_x_powers{};  // Σxᵏ·y

  void add(double x, double y) {
    const double x2 = x * x;
    x_powers[0] += 1.0;
    x_powers[1] += x;
    x_powers[2] += x2;
    x_powers[3] += x2 * x;
    x_powers[4] += x2 * x2;
    y_x_powers[0] += y;
    y_x_powers[1] += x * y;
    y_x_powers[2] += x2 * y;
  }
  [[nodiscard]] Eigen::Vector3d right_side() const { return {y_x_powers[0], y_x_powers[1], y_x_powers[2]}; }
  /// (c₀, c₁, c₂); nullopt where the normal equations are singular (fewer than three distinct x).
  [[nodiscard]] std::optional<Eigen::Vector3d> solve() const {
    const auto& s = x_powers;
    Eigen::Matrix3d ata;
    ata << s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4];
    const FixedCholesky<3> llt(ata);
    if (!llt.ok()) return std::nullopt;
    return llt.solve(right_side());
  }
};

}  // namespace rlgc
