// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

/// Fit times are scaled to this unit so the normal equations stay well conditioned.
constexpr double kTimeUnit_s = 1e-4;
/// Most crossings one side of a joint fit uses (EstimatorSettings::validate bounds skip + fit).
constexpr std::size_t kMaxFitPoints = 100;
/// A fit of a turnaround needs a curvature; flatter than this is not a dither turnaround.
constexpr double kMinCurvature_rad_per_s2 = 1.0;

double rel_phase(const TurnaroundWindow& w, const Crossing& c) {
  return static_cast<double>(c.level) * w.phase_step_rad - w.phase_ref_rad;
}

/// Least-squares quadratic through points, returns (b0, b1, b2) in scaled time.
std::optional<Eigen::Vector3d> quadratic(std::span<const Crossing> pts, const TurnaroundWindow& w) {
  if (pts.size() < 3) return std::nullopt;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d aty = Eigen::Vector3d::Zero();
  for (const Crossing& c : pts) {
    const double s = (c.time_s - w.t_ref_s) / kTimeUnit_s;
    const Eigen::Vector3d row(1.0, s, s * s);
    ata += row * row.transpose();
    aty += row * rel_phase(w, c);
  }
  Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  return Eigen::Vector3d(ldlt.solve(aty));
}

StepFit vertex_from(double c0, double c1, double c2, double step, const TurnaroundWindow& w) {
  StepFit f;
  const double curvature = 2.0 * c2 / (kTimeUnit_s * kTimeUnit_s);
  if (!(std::abs(curvature) > kMinCurvature_rad_per_s2) || !std::isfinite(step)) return f;
  f.ok = true;
  f.step_rad = step;
  f.curvature_rad_per_s2 = std::abs(curvature);
  f.phase_minimum = c2 > 0.0;
  // Vertex of the before-side parabola, moved up by half the step: the phase at the vertex.
  f.vertex_phase_rad = w.phase_ref_rad + c0 - c1 * c1 / (4.0 * c2) + 0.5 * step;
  return f;
}

}  // namespace

std::optional<EstimatorKind> parse_estimator(std::string_view name) {
  if (name == "none") return EstimatorKind::none;
  if (name == "paper") return EstimatorKind::paper;
  if (name == "joint") return EstimatorKind::joint;
  if (name == "model") return EstimatorKind::model;
  return std::nullopt;
}

std::string_view to_string(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::none: return "none";
    case EstimatorKind::paper: return "paper";
    case EstimatorKind::joint: return "joint";
    case EstimatorKind::model: return "model";
  }
  return "?";
}

std::string EstimatorSettings::validate() const {
  if (paper_points < 3 || paper_points > 8) {
    return "paper-points must be 3..8 (a quadratic needs at least 3 crossings per side)";
  }
  if (skip < 0) return "skip must be >= 0 crossings";
  // Four unknowns (c0, c1, c2, Δ) need at least two crossings per side.
  if (fit < 2) return "fit must be >= 2 crossings per side (the joint fit has 4 unknowns)";
  if (skip + fit > 100) return "skip + fit must be <= 100 crossings per side";
  if (!(forgetting > 0.9 && forgetting <= 1.0)) return "forgetting must be in (0.9, 1]";
  if (model_warmup < 0) return "model-warmup must be >= 0";
  return {};
}

int EstimatorSettings::window() const {
  // Zero crossings of sin ψ are every other quadrature crossing.
  const int paper_window = paper_zero_crossings_only ? 2 * paper_points : paper_points;
  return std::max(paper_window, skip + fit);
}

StepFit fit_paper(const TurnaroundWindow& w, int points, bool zero_crossings_only) {
  const auto n = static_cast<std::size_t>(points);
  // Levels are multiples of the phase step; a zero crossing of sin ψ is a multiple of π.
  const auto per_pi = static_cast<std::int64_t>(std::lround(kPi / w.phase_step_rad));
  auto usable = [&](const Crossing& c) {
    return !zero_crossings_only || per_pi <= 1 || c.level % per_pi == 0;
  };
  std::array<Crossing, 16> before{};
  std::array<Crossing, 16> after{};
  if (n > before.size()) return {};
  std::size_t nb = 0;
  for (auto it = w.before.rbegin(); it != w.before.rend() && nb < n; ++it) {
    if (usable(*it)) before[n - 1 - nb++] = *it;  // keep time order, nearest last
  }
  std::size_t na = 0;
  for (auto it = w.after.begin(); it != w.after.end() && na < n; ++it) {
    if (usable(*it)) after[na++] = *it;
  }
  if (nb < n || na < n) return {};
  const auto b = quadratic(std::span<const Crossing>(before.data(), n), w);
  const auto a = quadratic(std::span<const Crossing>(after.data(), n), w);
  if (!b || !a) return {};
  // Eq. 9: Δψ = ψ_a(t_ref) − ψ_b(t_ref); the vertex from the mean parabola.
  const Eigen::Vector3d mean = 0.5 * (*a + *b);
  const double step = (*a)(0) - (*b)(0);
  return vertex_from(mean(0) - 0.5 * step, mean(1), mean(2), step, w);
}

StepFit fit_joint(const TurnaroundWindow& w, int skip, int fit) {
  const auto need = static_cast<std::size_t>(skip + fit);
  if (w.before.size() < need || w.after.size() < need) return {};
  const auto before = w.before.last(need).first(static_cast<std::size_t>(fit));
  const auto after = w.after.first(need).last(static_cast<std::size_t>(fit));

  // Unknowns, in this order:
  //  0–3 (or 0–4) the shared motion: 1, s, the even shape, s³ (the amplitude change) — a
  //      sinusoidal dither is not a parabola over ±10 crossings (its s⁴ term reaches ≈ 0.1
  //      rad there), so the even part is the dither's own shape D(s) = (1 − cos ωs)/ω², or
  //      s² + s⁴ when ω is unknown;
  //  then Δ, the step;
  //  then two lock-in ripple terms (second pass only). Away from the vertex the lock-in
  //      leaves φ = ε·[cos(ψ+β)/ψ̇ + sin(ψ+β)·ψ̈/ψ̇³] at every crossing; the crossings sit at
  //      fixed levels, so that ripple aliases into a pattern that biases the step by up to 2×
  //      unless it is fitted. It is linear in (ε cos β, ε sin β).
  const bool shaped = w.dither_omega_rad_per_s > 0.0;
  const int motion = shaped ? 4 : 5;
  const int step_index = motion;
  constexpr int kMax = 8;
  const double omega_u = w.dither_omega_rad_per_s * kTimeUnit_s;  // per time unit
  using Vec = Eigen::Matrix<double, kMax, 1>;
  using Mat = Eigen::Matrix<double, kMax, kMax>;
  // Motion basis at s, with its first and second derivatives.
  auto motion_basis = [&](double s, Vec& row, Vec& d1, Vec& d2) {
    row.setZero();
    d1.setZero();
    d2.setZero();
    row(0) = 1.0;
    row(1) = s;
    d1(1) = 1.0;
    row(3) = s * s * s;
    d1(3) = 3.0 * s * s;
    d2(3) = 6.0 * s;
    if (shaped) {
      row(2) = (1.0 - std::cos(omega_u * s)) / (omega_u * omega_u);
      d1(2) = std::sin(omega_u * s) / omega_u;
      d2(2) = std::cos(omega_u * s);
    } else {
      row(2) = s * s;
      d1(2) = 2.0 * s;
      d2(2) = 2.0;
      row(4) = s * s * s * s;
      d1(4) = 4.0 * s * s * s;
      d2(4) = 12.0 * s * s;
    }
  };
  // Everything that does not depend on the first pass is computed once per crossing.
  struct Point {
    Vec row;
    Vec d1;
    Vec d2;
    double y;
    double cos_psi;
    double sin_psi;
  };
  std::array<Point, 2 * kMaxFitPoints> pts;
  std::size_t n_pts = 0;
  const bool quarter_levels = w.phase_step_rad == kPi / 2.0;
  auto collect = [&](const Crossing& c, double h) {
    if (n_pts == pts.size()) return;
    Point& pt = pts[n_pts++];
    const double s = (c.time_s - w.t_ref_s) / kTimeUnit_s;
    motion_basis(s, pt.row, pt.d1, pt.d2);
    pt.row(step_index) = h;
    pt.y = rel_phase(w, c);
    if (quarter_levels) {
      // ψ = level·π/2 exactly: its cosine and sine are 1, 0, −1, 0 by level mod 4.
      static constexpr std::array<double, 4> kCos{1.0, 0.0, -1.0, 0.0};
      static constexpr std::array<double, 4> kSin{0.0, 1.0, 0.0, -1.0};
      const auto q = static_cast<std::size_t>(((c.level % 4) + 4) % 4);
      pt.cos_psi = kCos[q];
      pt.sin_psi = kSin[q];
    } else {
      const double psi = static_cast<double>(c.level) * w.phase_step_rad;
      pt.cos_psi = std::cos(psi);
      pt.sin_psi = std::sin(psi);
    }
  };
  for (const Crossing& c : before) collect(c, 0.0);
  for (const Crossing& c : after) collect(c, 1.0);

  Vec p = Vec::Zero();
  bool have = false;
  for (int pass = 0; pass < 2; ++pass) {
    const int unknowns = pass == 0 ? motion + 1 : motion + 3;
    Mat ata = Mat::Zero();
    Vec aty = Vec::Zero();
    for (std::size_t i = 0; i < n_pts; ++i) {
      Point& pt = pts[i];
      double weight = 1.0;
      if (pass == 1) {
        // Timing noise maps to phase noise ∝ |ψ̇|: weight 1/ψ̇² from the first pass.
        const double rate = pt.d1.dot(p);   // rad per time unit
        const double accel = pt.d2.dot(p);  // rad per time unit²
        weight = 1.0 / std::max(rate * rate, 1e-6);
        const double inv_rate = 1.0 / rate;
        const double curv = accel * inv_rate * inv_rate * inv_rate;
        // In units where ε is per time unit: the coefficients are (ε cos β, ε sin β).
        pt.row(motion + 1) = pt.cos_psi * inv_rate + pt.sin_psi * curv;
        pt.row(motion + 2) = -pt.sin_psi * inv_rate + pt.cos_psi * curv;
      }
      // Plain fixed-size outer product: Eigen unrolls it (rankUpdate takes a generic path).
      ata.noalias() += (weight * pt.row) * pt.row.transpose();
      aty += weight * pt.y * pt.row;
    }
    for (int k = unknowns; k < kMax; ++k) ata(k, k) = 1.0;  // unknowns this pass leaves out
    Eigen::LDLT<Mat> ldlt(ata);
    if (ldlt.info() != Eigen::Success) break;
    const Vec next = ldlt.solve(aty);
    if (!next.allFinite()) break;
    p = next;
    have = true;
  }
  if (!have) return {};
  // Near s = 0 the motion is c0 + c1·s + (curvature/2)·s²; D(s) ≈ s²/2.
  const double half_curvature = shaped ? 0.5 * p(2) : p(2);
  return vertex_from(p(0), p(1), half_curvature, p(step_index), w);
}

}  // namespace rlgc
