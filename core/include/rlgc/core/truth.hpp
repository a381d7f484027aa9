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
  /// True phase step across the turnaround, ψ − ψ_L sampled at the peak dither rate before
  /// and after it (methods.md §5). Same sign convention as the Fresnel formula.
  double true_step_rad = 0.0;
  /// First-order prediction of the step (§2) with the simulator's own Ω_L, β.
  double fresnel_step_rad = 0.0;
};

/// The true phase error e = ψ_L − ψ (eq. 11), sampled once per half dither cycle at the peak
/// rate, where the lock-in ripple is smallest.
struct ErrorSample {
  std::size_t gyro = 0;
  double time_s = 0.0;
  double error_rad = 0.0;
};

}  // namespace rlgc
