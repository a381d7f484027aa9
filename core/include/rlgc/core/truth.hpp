// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What only a simulator knows: the lock-in-free twin's phase, hence the true lock-in error.
// A real gyro has none of this; the compensator uses it only to score itself.
#include <cstddef>
#include <cstdint>

namespace rlgc {

/// One dither turnaround as the simulator saw it.
struct TurnaroundTruth {
  std::size_t gyro = 0;
  double time_s = 0.0;              ///< where the lock-in-free phase rate crosses zero
  bool phase_minimum = false;       ///< ψ has a minimum here (rate goes − → +)
  double vertex_phase_rad = 0.0;    ///< ψ at the vertex (with lock-in)
  double curvature_rad_per_s2 = 0.0;  ///< |d²ψ/dt²| of the twin at the vertex
  /// True phase step across the turnaround: ψ − ψ_L, less its lock-in ripple, sampled at the
  /// peak dither rate before and after it (methods.md §5). Same sign convention as the
  /// Fresnel formula.
  double true_step_rad = 0.0;
  /// First-order prediction of the step (§2) with the simulator's own Ω_L, β.
  double fresnel_step_rad = 0.0;
};

/// The true phase error e = ψ_L − ψ (eq. 11), sampled once per half dither cycle at the peak
/// rate, where the lock-in ripple is smallest, and without that ripple.
///
/// Why without: at the peak rate the ripple is still ε·cos θ/ψ̇, up to Ω_L/Ω_d (5e-4 rad at
/// 28 cm with Ω_L 0.05 deg/s and 100 deg/s of dither), ten times a compensated walk's
/// full-cycle increment. It is bounded and no random walk (a compensated angle's Allan
/// deviation does not see it), but once an input rate turns θ from one sample to the next it
/// reads as one in full-cycle increments of the error: the compensated walk of the truth came
/// out 4-10x too large at 100-3600 deg/h. At Ω_in = 0 every sample sees the same θ and it
/// cancelled over each cycle. The simulator takes out its first-order part (VirtualGyro).
struct ErrorSample {
  std::size_t gyro = 0;
  double time_s = 0.0;
  double error_rad = 0.0;
};

}  // namespace rlgc
