// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Mechanical dither of one gyro: θ_d(t) = −A(t)·(cos ωt + (d/3)·cos 3ωt)/ω, so
// Ω_d = dθ_d/dt ≈ A(t)·(sin ωt + d·sin 3ωt), d the third-harmonic distortion (0: a pure sine).
// A real dither is a high-Q resonator, so its amplitude changes smoothly. A(t) is a uniform
// cubic B-spline (C², a plain cubic between knots) through one random control amplitude per
// cycle, with its knots at the peak-rate instants (k + 1/4)/f_d: every turnaround lies inside
// a knot interval, where the motion is perfectly smooth. (A spline with knots at the
// turnarounds puts a jump of A'' exactly where the compensator fits the motion.) Control
// amplitudes come from a counter-based generator keyed by (seed, cycle), so any time can be
// evaluated in any order with the same result; their noise is scaled so the amplitude at a
// turnaround has the requested RMS.
//
// A dither's resonance moves as the gyro warms (the flexure's stiffness changes with its
// temperature): the frequency may approach f_d + Δf as f(t) = f_d + Δf·(1 − e^(−t/τ)). The
// phase is then φ(t) = 2π∫f, the angle −A(t)·g(φ)/ω(t) (so A stays the peak rate), the
// amplitude's knots at the peak-rate phases φ = 2π(k + 1/4), and the rate and acceleration the
// angle's exact derivatives. Without a warm-up every figure is the fixed frequency's, the same
// doubles.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace rlgc::sim {

struct DitherState {
  double angle_rad = 0.0;
  double rate_rad_per_s = 0.0;
  double accel_rad_per_s2 = 0.0;
};

/// A dither frequency's warm-up: it approaches the starting frequency + hz with time
/// constant time_s (hz 0: a fixed frequency).
struct DitherWarmup {
  double hz = 0.0;
  double time_s = 1.0;
};

class Dither {
 public:
  using Warmup = DitherWarmup;
  Dither(double freq_hz, double mean_peak_rate_rad_per_s, double amplitude_noise,
         std::uint64_t seed, double distortion = 0.0, Warmup warmup = {});

  [[nodiscard]] DitherState at(double t_s) const;
  /// The same, given sin ωt and cos ωt (an integrator that steps in small increments can
  /// rotate them forward instead of calling sincos).
  [[nodiscard]] DitherState at(double t_s, double sin_wt, double cos_wt) const;
  /// Only the angle, given cos ωt (what an integrator stage needs).
  [[nodiscard]] double angle_at(double t_s, double cos_wt) const;
  /// The angle and rate of at(t_s, sin_wt, cos_wt), the same doubles, without the
  /// acceleration: what the integrator's step end needs (the acceleration's terms were ≈ a
  /// fifth of at()'s instructions, callgrind).
  [[nodiscard]] DitherState angle_rate_at(double t_s, double sin_wt, double cos_wt) const;
  /// ω at t = 0 (the fixed frequency's, without a warm-up).
  [[nodiscard]] double omega_rad_per_s() const { return omega_rad_per_s_; }
  [[nodiscard]] bool warms_up() const { return warmup_.hz != 0.0; }
  /// Cycles since t = 0: φ(t)/2π.
  [[nodiscard]] double cycles(double t_s) const {
    return warms_up() ? freq_hz_ * t_s + warmup_.hz * (t_s + warmup_.time_s * std::expm1(-t_s / warmup_.time_s))
                      : t_s * freq_hz_;
  }
  /// The phase advance φ(t + δ) − φ(t), without the cancellation of two large phases.
  [[gnu::cold]] [[nodiscard]] double phase_advance_rad(double t_s, double delta_s) const;
  /// The time the phase reaches `cycles` cycles.
  [[nodiscard]] double time_of_cycles(double cycles) const;
  /// The instantaneous frequency f(t).
  [[nodiscard]] double freq_at_hz(double t_s) const {
    return warms_up() ? freq_hz_ - warmup_.hz * std::expm1(-t_s / warmup_.time_s) : freq_hz_;
  }
  /// Control amplitude k of the spline (peak rate, rad/s).
  [[nodiscard]] double cycle_amplitude_rad_per_s(std::int64_t cycle) const;

  /// The frequency at t = 0 (and always, without a warm-up).
  [[nodiscard]] double freq_hz() const { return freq_hz_; }
  [[nodiscard]] double period_s() const { return 1.0 / freq_hz_; }
  [[nodiscard]] double half_period_s() const { return 0.5 / freq_hz_; }

 private:
  struct Amplitude {
    double value = 0.0;
    double d1 = 0.0;  // per second
    double d2 = 0.0;  // per second²
  };
  struct Shape {
    double g = 0.0;         // g(ωt)
    double minus_g1 = 0.0;  // −dg/dx
    double minus_g2 = 0.0;  // −d²g/dx²
  };
  [[nodiscard]] Shape shape(double s, double c) const;
  /// 1/ω(t) and its first two derivatives, for a dither that warms up.
  struct InverseOmega {
    double value = 0.0;
    double d1 = 0.0;
    double d2 = 0.0;
  };
  [[nodiscard]] InverseOmega inverse_omega(double t_s) const;
  /// at() and angle_rate_at(): one formula, the acceleration's terms only where asked for.
  template <bool kAcceleration>
  [[nodiscard]] DitherState state(double t_s, double s, double c) const;
  /// The same for a dither that warms up: out of the integrator's line (cold), so that the
  /// steady dither's step carries only one test of it (inlined, the warm-up's terms in every
  /// call had cost `rlgc simulate` 0.5 %).
  template <bool kAcceleration>
  [[gnu::cold, gnu::noinline]] DitherState warming_state(double t_s, double s, double c) const;
  [[gnu::cold, gnu::noinline]] Amplitude warming_amplitude(double t_s) const;
  struct Segment {
    std::int64_t index = std::numeric_limits<std::int64_t>::min();
    // The segment's cubic in the power basis of u: c0 + c1·u + c2·u² + c3·u³, from the
    // control amplitudes index−1 … index+2 (evaluated by Horner's rule: this runs for every
    // step of the gyro, the B-spline basis only once per knot).
    std::array<double, 4> coef{};
  };
  [[nodiscard]] Amplitude amplitude(double t_s) const;
  [[nodiscard]] double amplitude_value(double t_s) const;
  /// The spline parameter u of t_s in its knot interval, with that interval's cubic cached.
  [[nodiscard]] double segment_u(double t_s) const;
  /// The same, given the knots' count at t_s (cycles − 1/4).
  [[nodiscard]] double segment_u_at(double knots) const;
  /// The amplitude and its derivatives per unit of u (per knot interval, per knot interval²)
  /// at that count: amplitude() and warming_amplitude() scale them by du/dt.
  [[nodiscard]] Amplitude amplitude_per_u(double knots) const;
  [[gnu::noinline]] void refresh_segment(std::int64_t index) const;

  double freq_hz_;
  double omega_rad_per_s_;
  double inv_omega_s_;
  double mean_rad_per_s_;
  double noise_;
  std::uint64_t seed_;
  double distortion_;
  double control_noise_;  // control-point noise giving `amplitude_noise` at turnarounds
  Warmup warmup_;
  // The control amplitudes are a pure function of the index; caching only saves the draws
  // and the change of basis.
  mutable Segment cache_;
};

}  // namespace rlgc::sim
