// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// ψ(t) over one integrator step as a cubic Hermite polynomial in u = (t − t0)/h, built from
// ψ and dψ/dt at both ends. Its error is h⁴/384·max|ψ⁗|: far below the 0.1 ns target at the
// default step sizes (docs/virtual-gyro.md).
#include <array>

namespace rlgc::sim {

class PhaseSegment {
 public:
  PhaseSegment(double t0_s, double h_s, double psi0_rad, double rate0_rad_per_s,
               double psi1_rad, double rate1_rad_per_s);

  [[nodiscard]] double t0_s() const { return t0_; }
  [[nodiscard]] double h_s() const { return h_; }
  [[nodiscard]] double value(double u) const;
  [[nodiscard]] double derivative_per_u(double u) const;
  /// Breakpoints 0 = u_0 < … < u_n = 1 between which ψ is monotonic (n ≤ 3).
  [[nodiscard]] int monotonic_pieces(std::array<double, 4>& breaks) const;
  /// The u in [ua, ub] where ψ = level, given ψ is monotonic there and brackets the level.
  [[nodiscard]] double solve(double level_rad, double ua, double ub) const;
  /// The same, with ψ(ua) and ψ(ub) already known.
  [[nodiscard]] double solve(double level_rad, double ua, double ub, double psi_a,
                             double psi_b) const;

 private:
  double t0_;
  double h_;
  std::array<double, 4> c_{};  // power basis in u
};

}  // namespace rlgc::sim
