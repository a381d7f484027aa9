// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/dither.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rlgc/core/units.hpp"
#include "counter_normal.hpp"
#include "floor_int.hpp"

namespace rlgc::sim {
namespace {
/// No amplitude may turn negative: control draws are truncated here.
constexpr double kTruncateSigma = 4.0;
}  // namespace

/// RMS weight of the spline at a turnaround (u = 1/4 or 3/4 of a knot interval):
/// √Σ b_i(1/4)² with b = (27, 235, 121, 1)/384. The control noise is divided by it.
constexpr double kTurnaroundWeightRms = 0.69194;
constexpr double kThird = 1.0 / 3.0;

Dither::Dither(double freq_hz, double mean_peak_rate_rad_per_s, double amplitude_noise,
               std::uint64_t seed, double distortion, Warmup warmup)
    : freq_hz_(freq_hz),
      omega_rad_per_s_(kTwoPi * freq_hz),
      inv_omega_s_(1.0 / omega_rad_per_s_),
      mean_rad_per_s_(mean_peak_rate_rad_per_s),
      noise_(amplitude_noise),
      seed_(seed),
      distortion_(distortion),
      control_noise_(amplitude_noise / kTurnaroundWeightRms),
      warmup_(warmup) {}

double Dither::phase_advance_rad(double t_s, double delta_s) const {
  if (!warms_up()) return omega_rad_per_s_ * delta_s;
  // 2π·[f_d·δ + Δf·(δ + τ·e^(−t/τ)·(e^(−δ/τ) − 1))]: every term as small as δ.
  const double tau = warmup_.time_s;
  return kTwoPi * (freq_hz_ * delta_s + warmup_.hz * (delta_s + tau * std::exp(-t_s / tau) * std::expm1(-delta_s / tau)));
}

double Dither::time_of_cycles(double target_cycles) const {
  double t = target_cycles / freq_hz_;
  if (!warms_up()) return t;
  // φ is smooth and its slope f(t) > 0 changes by a fraction of a percent: Newton converges
  // in a few steps from the fixed frequency's time.
  constexpr int kMaxIterations = 50;
  for (int i = 0; i < kMaxIterations; ++i) {
    const double step = (cycles(t) - target_cycles) / freq_at_hz(t);
    t -= step;
    if (std::abs(step) <= std::numeric_limits<double>::epsilon() * std::abs(t)) break;
  }
  return t;
}

Dither::InverseOmega Dither::inverse_omega(double t_s) const {
  const double tau = warmup_.time_s;
  const double decay = std::exp(-t_s / tau);
  const double w = kTwoPi * (freq_hz_ + warmup_.hz * (1.0 - decay));
  const double w1 = kTwoPi * warmup_.hz * decay / tau;
  const double w2 = -w1 / tau;
  const double v = 1.0 / w;
  return {v, -w1 * v * v, (-w2 + 2.0 * w1 * w1 * v) * v * v};
}

double Dither::cycle_amplitude_rad_per_s(std::int64_t cycle) const {
  if (noise_ == 0.0) return mean_rad_per_s_;
  return mean_rad_per_s_ * (1.0 + control_noise_ * detail::normal_from_counter(seed_, cycle, kTruncateSigma));
}

void Dither::refresh_segment(std::int64_t index) const {
  cache_.index = index;
  std::array<double, 4> p{};
  for (std::int64_t i = 0; i < 4; ++i) p[static_cast<std::size_t>(i)] = cycle_amplitude_rad_per_s(index - 1 + i);
  // The uniform cubic B-spline's segment, (1/6)·[(1−u)³·p0 + (3u³ − 6u² + 4)·p1 +
  // (−3u³ + 3u² + 3u + 1)·p2 + u³·p3], in powers of u.
  constexpr double kSixth = 1.0 / 6.0;
  cache_.coef = {kSixth * (p[0] + 4.0 * p[1] + p[2]), 0.5 * (p[2] - p[0]), 0.5 * (p[0] - 2.0 * p[1] + p[2]),
                 kSixth * (-p[0] + 3.0 * p[1] - 3.0 * p[2] + p[3])};
}

inline double Dither::segment_u(double t_s) const {
  // Knot j at (j + 1/4)·T; segment j spans [knot j, knot j+1). The segment changes once a
  // cycle, so the refresh stays out of line and this part inlines into every step.
  return segment_u_at(t_s * freq_hz_ - 0.25);
}

inline double Dither::segment_u_at(double knots) const {
  const std::int64_t index = floor_to_int64(knots);
  if (cache_.index != index) refresh_segment(index);
  return knots - static_cast<double>(index);
}

inline double Dither::amplitude_value(double t_s) const {
  const double u = segment_u(t_s);
  const auto& c = cache_.coef;
  return c[0] + u * (c[1] + u * (c[2] + u * c[3]));
}

inline Dither::Amplitude Dither::amplitude_per_u(double knots) const {
  const double u = segment_u_at(knots);
  const auto& c = cache_.coef;
  Amplitude a;
  a.value = c[0] + u * (c[1] + u * (c[2] + u * c[3]));
  a.d1 = c[1] + u * (2.0 * c[2] + 3.0 * u * c[3]);
  a.d2 = 2.0 * c[2] + 6.0 * u * c[3];
  return a;
}

inline Dither::Amplitude Dither::amplitude(double t_s) const {
  Amplitude a = amplitude_per_u(t_s * freq_hz_ - 0.25);
  a.d1 = a.d1 * freq_hz_;
  a.d2 = a.d2 * freq_hz_ * freq_hz_;
  return a;
}

Dither::Amplitude Dither::warming_amplitude(double t_s) const {
  // u = cycles(t) − 0.25 − index: du/dt = f(t), d²u/dt² = f'(t).
  Amplitude a = amplitude_per_u(cycles(t_s) - 0.25);
  const double f = freq_at_hz(t_s);
  const double f1 = warmup_.hz * std::exp(-t_s / warmup_.time_s) / warmup_.time_s;
  a.d2 = a.d2 * f * f + a.d1 * f1;
  a.d1 = a.d1 * f;
  return a;
}

DitherState Dither::at(double t_s) const {
  const double n = cycles(t_s);
  // Phase from the cycle fraction keeps the argument small however long the session.
  const double wt = kTwoPi * (n - std::floor(n));
  return at(t_s, std::sin(wt), std::cos(wt));
}

double Dither::angle_at(double t_s, double c) const {
  const double shape = distortion_ == 0.0 ? c : c + distortion_ * kThird * (4.0 * c * c - 3.0) * c;
  if (warms_up()) return -warming_amplitude(t_s).value * shape * inverse_omega(t_s).value;
  return -amplitude_value(t_s) * shape * inv_omega_s_;
}

inline Dither::Shape Dither::shape(double s, double c) const {
  // The motion's shape g(x) = cos x + (d/3)·cos 3x and its derivatives, with cos 3x and
  // sin 3x from cos x and sin x (no further trigonometry).
  Shape out{c, s, c};
  if (distortion_ != 0.0) {
    const double c3 = (4.0 * c * c - 3.0) * c;
    const double s3 = (3.0 - 4.0 * s * s) * s;
    out.g += distortion_ * kThird * c3;
    out.minus_g1 += distortion_ * s3;
    out.minus_g2 += 3.0 * distortion_ * c3;
  }
  return out;
}

template <bool kAcceleration>
inline DitherState Dither::state(double t_s, double s, double c) const {
  if (warms_up()) return warming_state<kAcceleration>(t_s, s, c);
  const Amplitude a = amplitude(t_s);
  const Shape x = shape(s, c);
  DitherState out;
  const double g_over_w = x.g * inv_omega_s_;
  out.angle_rad = -a.value * g_over_w;
  out.rate_rad_per_s = a.value * x.minus_g1 - a.d1 * g_over_w;
  if constexpr (kAcceleration) {
    out.accel_rad_per_s2 = a.value * omega_rad_per_s_ * x.minus_g2 + 2.0 * a.d1 * x.minus_g1 - a.d2 * g_over_w;
  }
  return out;
}

template <bool kAcceleration>
DitherState Dither::warming_state(double t_s, double s, double c) const {
  const Amplitude a = warming_amplitude(t_s);
  const Shape x = shape(s, c);
  DitherState out;
  // θ = −A·g(φ)·v with v = 1/ω(t) and φ' = ω: θ' = A·(−g') − A'·g·v − A·g·v', and θ'' adds to
  // the fixed frequency's terms −2A'·g·v' + A·ω·(−g')·v' − A·g·v''.
  const InverseOmega v = inverse_omega(t_s);
  const double g_over_w = x.g * v.value;
  out.angle_rad = -a.value * g_over_w;
  out.rate_rad_per_s = a.value * x.minus_g1 - a.d1 * g_over_w - a.value * x.g * v.d1;
  if constexpr (kAcceleration) {
    const double w = 1.0 / v.value;
    out.accel_rad_per_s2 = a.value * w * x.minus_g2 + 2.0 * a.d1 * x.minus_g1 - a.d2 * g_over_w -
                           2.0 * a.d1 * x.g * v.d1 + a.value * w * x.minus_g1 * v.d1 - a.value * x.g * v.d2;
  }
  return out;
}

DitherState Dither::at(double t_s, double s, double c) const { return state<true>(t_s, s, c); }

DitherState Dither::angle_rate_at(double t_s, double s, double c) const { return state<false>(t_s, s, c); }

}  // namespace rlgc::sim
