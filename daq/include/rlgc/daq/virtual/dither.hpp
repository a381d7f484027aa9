#pragma once
// Mechanical dither of one gyro: θ_d(t) = −A(t)·cos(ωt)/ω, so Ω_d = dθ_d/dt ≈ A(t)·sin(ωt).
// A real dither is a high-Q resonator, so its amplitude changes smoothly: A(t) moves from
// the amplitude of cycle k to that of cycle k+1 along a smoothstep, which keeps θ_d, Ω_d and
// dΩ_d/dt continuous. Each cycle's amplitude is drawn from a counter-based generator keyed by
// (seed, cycle), so any time can be evaluated in any order with the same result.
#include <cstdint>

namespace rlgc::sim {

struct DitherState {
  double angle_rad = 0.0;
  double rate_rad_per_s = 0.0;
  double accel_rad_per_s2 = 0.0;
};

class Dither {
 public:
  Dither(double freq_hz, double mean_peak_rate_rad_per_s, double amplitude_noise,
         std::uint64_t seed);

  [[nodiscard]] DitherState at(double t_s) const;
  /// The same, given sin ωt and cos ωt (an integrator that steps in small increments can
  /// rotate them forward instead of calling sincos).
  [[nodiscard]] DitherState at(double t_s, double sin_wt, double cos_wt) const;
  /// Only the angle, given cos ωt (what an integrator stage needs).
  [[nodiscard]] double angle_at(double t_s, double cos_wt) const;
  [[nodiscard]] double omega_rad_per_s() const { return omega_rad_per_s_; }
  /// Peak rate of cycle k (the random amplitude).
  [[nodiscard]] double cycle_amplitude_rad_per_s(std::int64_t cycle) const;

  [[nodiscard]] double freq_hz() const { return freq_hz_; }
  [[nodiscard]] double period_s() const { return 1.0 / freq_hz_; }
  [[nodiscard]] double half_period_s() const { return 0.5 / freq_hz_; }

 private:
  struct CycleAmplitudes {
    std::int64_t cycle = -1;
    double start = 0.0;   // amplitude at the start of the cycle
    double change = 0.0;  // to the start of the next one
  };
  [[nodiscard]] const CycleAmplitudes& amplitudes(std::int64_t cycle) const;

  double freq_hz_;
  double omega_rad_per_s_;
  double inv_omega_s_;
  double mean_rad_per_s_;
  double noise_;
  std::uint64_t seed_;
  // The amplitudes are a pure function of the cycle; caching them only saves the draws.
  mutable CycleAmplitudes cache_;
};

}  // namespace rlgc::sim
