// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/fresnel.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace rlgc {
namespace {

/// Table nodes per unit of x. An x is at most τ = 1/(2·kNodesPerUnit) from its node, where
/// the integrand's phase turns by π·x·τ ≤ 0.025 rad: three Gauss–Legendre points integrate
/// that to ≈ 1e-17, and the rotation from the node's phasor is a short series.
constexpr int kNodesPerUnit = 512;
constexpr int kNodes = static_cast<int>(kFresnelTableMax) * kNodesPerUnit + 1;

struct Node {
  std::complex<double> integral;
  std::complex<double> phasor;
};

std::complex<double> integrand(double t) {
  const double phase = 0.5 * std::numbers::pi * t * t;
  return {std::cos(phase), std::sin(phase)};
}

/// ∫ₐᵇ exp(iπt²/2) dt by six Gauss–Legendre points (the table's panels, once).
std::complex<double> gauss6(double a, double b) {
  static constexpr std::array<double, 3> kNode{0.2386191860831969086, 0.6612093864662645136, 0.9324695142031520278};
  static constexpr std::array<double, 3> kWeight{0.4679139345726910473, 0.3607615730481386076, 0.1713244923791703450};
  const double mid = 0.5 * (a + b);
  const double half = 0.5 * (b - a);
  std::complex<double> sum{};
  for (std::size_t i = 0; i < kNode.size(); ++i) {
    sum += kWeight[i] * (integrand(mid - half * kNode[i]) + integrand(mid + half * kNode[i]));
  }
  return half * sum;
}

const std::vector<Node>& table() {
  static const std::vector<Node> nodes = [] {
    std::vector<Node> t(static_cast<std::size_t>(kNodes));
    constexpr double step = 1.0 / kNodesPerUnit;
    t[0].phasor = 1.0;
    // Neumaier's compensated sum over the panels: a plain one drifts by ≈ 4e-15 at the end.
    double re = 0.0;
    double im = 0.0;
    double lost_re = 0.0;
    double lost_im = 0.0;
    auto add = [](double& total, double& lost, double v) {
      const double next = total + v;
      lost += std::abs(total) >= std::abs(v) ? (total - next) + v : (v - next) + total;
      total = next;
    };
    for (int j = 1; j < kNodes; ++j) {
      const auto i = static_cast<std::size_t>(j);
      const std::complex<double> panel = gauss6((j - 1) * step, j * step);
      add(re, lost_re, panel.real());
      add(im, lost_im, panel.imag());
      t[i].integral = {re + lost_re, im + lost_im};
      t[i].phasor = integrand(j * step);
    }
    return t;
  }();
  return nodes;
}

/// cos γ and sin γ for |γ| ≤ 0.03 by their Taylor series: the first term left out is below
/// 1e-17. (Plain doubles: a std::complex product goes through libgcc's NaN-checking call.)
struct Rotation {
  double c;
  double s;
};
Rotation small_rotation(double g) {
  const double g2 = g * g;
  return {1.0 - g2 * (1.0 / 2.0 - g2 * (1.0 / 24.0 - g2 * (1.0 / 720.0))),
          g * (1.0 - g2 * (1.0 / 6.0 - g2 * (1.0 / 120.0 - g2 * (1.0 / 5040.0))))};
}

/// A complex value v times the rotation r, in plain doubles.
std::complex<double> rotated(std::complex<double> v, Rotation r) {
  return {v.real() * r.c - v.imag() * r.s, v.real() * r.s + v.imag() * r.c};
}

/// The table's node nearest x (0 ≤ x < kFresnelTableMax), its x and x's offset from it.
struct Near {
  const Node* node;
  double xj;
  double tau;
  /// exp(iπ(xj + t)²/2) = exp(iπxj²/2)·exp(iπt(xj + t/2)): the angle that turns the node's
  /// phasor into the integrand at xj + t.
  [[nodiscard]] double turn_rad(double t) const { return std::numbers::pi * t * (xj + 0.5 * t); }
  /// The phasor exp(iπx²/2): the node's turned by a short series.
  [[nodiscard]] std::complex<double> phasor() const { return rotated(node->phasor, small_rotation(turn_rad(tau))); }
};
Near nearest(double x) {
  const int j = static_cast<int>(x * kNodesPerUnit + 0.5);
  return {&table()[static_cast<std::size_t>(j)], static_cast<double>(j) / kNodesPerUnit,
          x - static_cast<double>(j) / kNodesPerUnit};
}

/// The tail's table: Δg, Δf every 1/kTailPerUnit from just below kFresnelTailMin to just
/// beyond kFresnelTableMax (a cubic through four nodes needs one more on each side).
constexpr int kTailPerUnit = 256;
constexpr double kTailStart = kFresnelTailMin - 2.0 / kTailPerUnit;
constexpr int kTailNodes = static_cast<int>((kFresnelTableMax - kTailStart) * kTailPerUnit) + 4;

struct TailNode {
  double dg;
  double df;
};

const std::vector<TailNode>& tail_table() {
  static const std::vector<TailNode> nodes = [] {
    std::vector<TailNode> t(static_cast<std::size_t>(kTailNodes));
    const double pi = std::numbers::pi;
    for (int j = 0; j < kTailNodes; ++j) {
      const double x = kTailStart + static_cast<double>(j) / kTailPerUnit;
      // g + i·f = ((1+i)/2 − F(x))·exp(−iπx²/2), F from the Gauss–Legendre panels.
      const std::complex<double> f = fresnel_value(x).integral;
      const std::complex<double> e = integrand(x);
      const std::complex<double> gf = (std::complex<double>(0.5, 0.5) - f) * std::conj(e);
      t[static_cast<std::size_t>(j)] = {gf.real() - 1.0 / (pi * pi * x * x * x), gf.imag() - 1.0 / (pi * x)};
    }
    return t;
  }();
  return nodes;
}

/// C(x) = ½ + f·sin(πx²/2) − g·cos(πx²/2), S(x) = ½ − f·cos(πx²/2) − g·sin(πx²/2), with the
/// auxiliary functions' asymptotic series f ~ (1/πx)·Σ(−1)ᵐ(4m−1)!!/(πx²)²ᵐ and
/// g ~ (1/π²x³)·Σ(−1)ᵐ(4m+1)!!/(πx²)²ᵐ; at x ≥ 8 their twelfth terms are below 1e-30 of the
/// first and still falling.
FresnelValue asymptotic(double x) {
  const double pi = std::numbers::pi;
  const double z = pi * x * x;
  const double inv_z2 = 1.0 / (z * z);
  double f = 0.0;
  double g = 0.0;
  double f_term = 1.0;
  double g_term = 1.0;
  constexpr int kTerms = 12;
  for (int m = 0; m < kTerms; ++m) {
    f += f_term;
    g += g_term;
    f_term *= -(4.0 * m + 1.0) * (4.0 * m + 3.0) * inv_z2;
    g_term *= -(4.0 * m + 3.0) * (4.0 * m + 5.0) * inv_z2;
  }
  f /= pi * x;
  g /= pi * pi * x * x * x;
  const std::complex<double> e = integrand(x);
  return {{0.5 + f * e.imag() - g * e.real(), 0.5 - f * e.real() - g * e.imag()}, e};
}

}  // namespace

FresnelTail fresnel_tail(double x) {
  const double ax = std::abs(x);
  // Cubic (four-point Lagrange) in the offset from the second of four nodes.
  const double pos = (ax - kTailStart) * kTailPerUnit;
  const int i = static_cast<int>(pos) - 1;
  const double t = pos - static_cast<double>(i + 1);
  constexpr double kSixth = 1.0 / 6.0;  // a product: a division by 6 is not folded into one
  const double w0 = -t * (t - 1.0) * (t - 2.0) * kSixth;
  const double w1 = (t + 1.0) * (t - 1.0) * (t - 2.0) * 0.5;
  const double w2 = -(t + 1.0) * t * (t - 2.0) * 0.5;
  const double w3 = (t + 1.0) * t * (t - 1.0) * kSixth;
  const TailNode* n = &tail_table()[static_cast<std::size_t>(i)];
  return {w0 * n[0].dg + w1 * n[1].dg + w2 * n[2].dg + w3 * n[3].dg,
          w0 * n[0].df + w1 * n[1].df + w2 * n[2].df + w3 * n[3].df, nearest(ax).phasor()};
}

FresnelValue fresnel_value(double x) {
  if (x < 0.0) {
    const FresnelValue v = fresnel_value(-x);
    return {-v.integral, v.phasor};
  }
  if (!(x < kFresnelTableMax)) {
    if (std::isfinite(x)) return asymptotic(x);
    return {{0.5, 0.5}, {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()}};
  }
  const Near near = nearest(x);
  // Three-point Gauss–Legendre over [0, τ], each point's integrand the node's phasor turned
  // by a small angle.
  constexpr double kG = 0.7745966692414833770;  // √(3/5)
  auto turn = [&](double t) { return small_rotation(near.turn_rad(t)); };
  const double h = 0.5 * near.tau;
  const Rotation lo = turn(h - h * kG);
  const Rotation mid = turn(h);
  const Rotation hi = turn(h + h * kG);
  const Rotation sum{h * ((5.0 / 9.0) * (lo.c + hi.c) + (8.0 / 9.0) * mid.c),
                     h * ((5.0 / 9.0) * (lo.s + hi.s) + (8.0 / 9.0) * mid.s)};
  const double pc = near.node->phasor.real();
  const double ps = near.node->phasor.imag();
  return {{near.node->integral.real() + pc * sum.c - ps * sum.s, near.node->integral.imag() + pc * sum.s + ps * sum.c},
          near.phasor()};
}

}  // namespace rlgc
