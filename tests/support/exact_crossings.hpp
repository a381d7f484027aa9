// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Exact quadrature crossings of an analytic phase ψ(t), for the edge fit's tests: no card tick
// and no detector, so what a test sees is the fit's own doing.
#include <cmath>
#include <vector>

#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"

namespace rlgc::test {

/// One quadrature level of ψ.
inline constexpr double kQuadratureStep_rad = M_PI / 2.0;

/// A root of f between a and b (f(a), f(b) of opposite signs), to the double's resolution.
template <typename F>
double bisect(F&& f, double a, double b) {
  const bool rising = f(a) < 0.0;
  for (int it = 0; it < 200 && a < b; ++it) {
    const double m = 0.5 * (a + b);
    if (m == a || m == b) break;
    if ((f(m) < 0.0) == rising) {
      a = m;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

/// Calls on(t, level_rad) for every quadrature level ψ crosses between from_s and to_s, in
/// time order; ψ must be monotonic there (between two turnarounds).
template <typename Psi, typename OnCrossing>
void for_each_crossing(Psi&& psi, double from_s, double to_s, OnCrossing&& on) {
  const int direction = psi(to_s) > psi(from_s) ? 1 : -1;
  auto level = static_cast<long>(direction > 0 ? std::floor(psi(from_s) / kQuadratureStep_rad) + 1
                                               : std::ceil(psi(from_s) / kQuadratureStep_rad) - 1);
  for (;; level += direction) {
    const double target = static_cast<double>(level) * kQuadratureStep_rad;
    if ((psi(to_s) - target) * direction < 0.0) break;
    on(bisect([&](double t) { return psi(t) - target; }, from_s, to_s), target);
  }
}

/// Every fit a stripper makes, in order.
struct FitRecords final : EdgeFitLog {
  std::vector<EdgeFit> records;
  void on_fit(const EdgeFit& fit) override { records.push_back(fit); }
};

/// A sinusoidal dither on a constant input rate, its amplitude optionally swinging:
/// ψ(t) = Ω·t + A(t)·sin(ωt + φ₀), A(t) = A·(1 + swing·sin 2πf_s·t).
struct SineDither {
  double dither_hz = 400.0;
  double amplitude_rad = 120.0;
  double swing = 0.0;
  double swing_hz = 37.0;
  double input_rad_per_s = 3.0;
  double phase0_rad = 0.4;
  /// A third harmonic in phase, as a fraction of the fundamental's amplitude (a stiffening
  /// flexure): its zeros are the fundamental's, so zero_near_s holds.
  double distortion = 0.0;
  /// The dither's frequency steps by this much at step_at_s (its phase continuous): the
  /// zeros' spacing changes there at once, as a spacing followed over windows does not.
  double step_hz = 0.0;
  double step_at_s = 0.0;

  [[nodiscard]] double omega_rad_per_s() const { return 2.0 * M_PI * dither_hz; }
  [[nodiscard]] double half_s() const { return 0.5 / dither_hz; }
  /// The dither's phase ωt + φ₀ (and its step's), and its rate.
  [[nodiscard]] double phase(double t) const {
    return omega_rad_per_s() * t + phase0_rad + (t > step_at_s ? 2.0 * M_PI * step_hz * (t - step_at_s) : 0.0);
  }
  [[nodiscard]] double phase_rate(double t) const {
    return omega_rad_per_s() + (t > step_at_s ? 2.0 * M_PI * step_hz : 0.0);
  }
  [[nodiscard]] double amplitude(double t) const {
    return amplitude_rad * (1.0 + swing * std::sin(2.0 * M_PI * swing_hz * t));
  }
  [[nodiscard]] double psi(double t) const {
    const double p = phase(t);
    return input_rad_per_s * t + amplitude(t) * (std::sin(p) + distortion * std::sin(3.0 * p));
  }
  [[nodiscard]] double psi_rate(double t) const {
    const double p = phase(t);
    const double da = amplitude_rad * swing * 2.0 * M_PI * swing_hz * std::cos(2.0 * M_PI * swing_hz * t);
    return input_rad_per_s + da * (std::sin(p) + distortion * std::sin(3.0 * p)) +
           amplitude(t) * phase_rate(t) * (std::cos(p) + 3.0 * distortion * std::cos(3.0 * p));
  }
  /// Turnaround k: near ωt + φ₀ = π/2 + kπ, where the rate changes sign.
  [[nodiscard]] double turn_s(int k) const {
    const double near_s = (M_PI / 2.0 + k * M_PI - phase0_rad) / omega_rad_per_s();
    return bisect([&](double t) { return psi_rate(t); }, near_s - 0.1 * half_s(), near_s + 0.1 * half_s());
  }
  /// The dither zero (its phase kπ) nearest t.
  [[nodiscard]] double zero_near_s(double t) const {
    const double k_pi = std::round(phase(t) / M_PI) * M_PI;
    const double before_s = (k_pi - phase0_rad) / omega_rad_per_s();
    if (step_hz == 0.0 || before_s <= step_at_s) return before_s;
    return step_at_s + (k_pi - phase(step_at_s)) / phase_rate(step_at_s + 1.0);
  }
};

/// Feeds `stripper` half cycles 1 … half_cycles of the dither: turnaround k − 1, then the
/// exact crossings up to turnaround k. before_crossing(k, t_s) runs before each crossing is
/// given (a test's spurious turnarounds).
template <typename BeforeCrossing>
void feed_half_cycles(DitherStripper& stripper, const SineDither& dither, int half_cycles,
                      BeforeCrossing&& before_crossing) {
  double from_s = dither.turn_s(0);
  for (int k = 1; k <= half_cycles; ++k) {
    stripper.on_turnaround(from_s, 0.0, dither.dither_hz);
    const double to_s = dither.turn_s(k);
    for_each_crossing([&](double t) { return dither.psi(t); }, from_s, to_s, [&](double t, double level) {
      before_crossing(k, t);
      stripper.on_crossing(t, level);
    });
    from_s = to_s;
  }
}

}  // namespace rlgc::test
