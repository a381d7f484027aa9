// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One virtual RLG: eq. 10 of the seed paper integrated in time, read out by a quadrature
// detector, with its lock-in-free twin as the truth.
//
// The twin ψ_L(t) = ψ_0 + 2πK·(Ω_in·t + θ_d(t) − θ_d(0)) + W(t) is known in closed form (W is
// the optional white-rate-noise walk, shared with the real gyro), so RK4 integrates only the
// lock-in deviation φ = ψ − ψ_L:   dφ/dt = −2πK·Ω_L(t)·sin(ψ_L(t) + φ + β(t)).
// The true error of eq. 11 is then e = ψ_L − ψ = −φ, exactly, with no second integration.
// Step size: at most max_phase_step_rad of ψ and max_time_step_s of time; step nodes land
// exactly on every turnaround vertex and on every peak-rate sample time.
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "rlgc/core/truth.hpp"
#include "rlgc/daq/virtual/analog_edge.hpp"
#include "rlgc/daq/virtual/comparator_bank.hpp"
#include "rlgc/daq/virtual/dither.hpp"
#include "rlgc/daq/virtual/drift_walk.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"

namespace rlgc::sim {

struct GyroOutput {
  std::vector<AnalogEdge> edges;
  std::vector<TurnaroundTruth> turnarounds;
  std::vector<ErrorSample> error_samples;

  void clear() {
    edges.clear();
    turnarounds.clear();
    error_samples.clear();
  }
};

class VirtualGyro {
 public:
  /// Throws std::invalid_argument with validate()'s message for impossible parameters.
  VirtualGyro(const GyroParams& params, std::uint64_t seed, std::size_t index = 0);

  /// Appends everything that happens before t_end_s (edges, completed turnarounds, samples).
  /// The result does not depend on how the time is cut into calls.
  void run_until(double t_end_s, GyroOutput& out);

  [[nodiscard]] const GyroParams& params() const { return params_; }
  [[nodiscard]] double k_fringes_per_rad() const { return k_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  /// The gyro's phase right now (for tests).
  [[nodiscard]] double psi_rad() const { return psi_; }

 private:
  struct Twin {
    double psi_rad;
    double rate_rad_per_s;
    double accel_rad_per_s2;
  };
  [[nodiscard]] Twin twin(double t_s, double walk_rad) const;
  [[nodiscard]] Twin twin(double t_s, double walk_rad, const DitherState& d) const;
  [[nodiscard]] double twin_phase(double t_s, double walk_rad, double dither_angle_rad) const;
  void reset_dither_rotor();
  void reset_theta();
  [[nodiscard]] double lockin_gain(double t_s) const;  // 2πK·Ω_L(t)
  [[nodiscard]] double beta(double t_s) const;
  /// Σ h_n·sin(n·ψ + β_n(t)) of the lock-in harmonics (0 without them).
  [[nodiscard]] double harmonics(double psi_rad, double t_s) const;
  [[nodiscard]] double vertex_time(std::int64_t turnaround) const;
  [[nodiscard]] double sample_time(std::int64_t sample) const;
  void step();
  void on_vertex();
  void on_sample();
  /// The lock-in ripple of φ at t_ (first order in ε/ψ̇), which the truth leaves out.
  [[nodiscard]] double lockin_ripple_rad() const;

  GyroParams params_;
  std::size_t index_;
  double k_;
  double input_rate_;
  double dither_angle0_;
  double psi_init_;
  double walk_sigma_;  // rad per √s of the rate-noise walk in ψ
  // A harmonic n of the lock-in turns n times faster than the beat: the step control bounds
  // its phase per step, max_phase_step_rad divided by the highest n.
  double max_phase_step_rad_ = 0.0;
  // Ω_L·2πK and β when nothing makes them change with time.
  bool gain_varies_ = true;
  double gain_fixed_ = 0.0;
  bool beta_varies_ = true;
  double beta_fixed_ = 0.0;
  Dither dither_;
  DriftWalk lockin_walk_;
  DriftWalk beta_walk_;
  ComparatorBank comparators_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  // Integrator state at t_.
  double t_ = 0.0;
  double phi_ = 0.0;     // ψ − ψ_L
  double f_ = 0.0;       // dφ/dt
  double walk_ = 0.0;    // W(t)
  double twin_rate_ = 0.0;
  double psi_ = 0.0;
  // sin ωt, cos ωt at t_, rotated forward step by step and recomputed at every node.
  double rotor_sin_ = 0.0;
  double rotor_cos_ = 1.0;
  // θ = ψ + β at t_ with its sin and cos, carried from step to step by rotation and
  // recomputed at every node (so rounding cannot accumulate beyond one node interval).
  double beta_ = 0.0;
  double sin_theta_ = 0.0;
  double cos_theta_ = 1.0;
  std::uint64_t steps_ = 0;

  // Schedule: turnaround j is near j·T/2 (j ≥ 1), sample m at (2m+1)·T/4 between them.
  std::int64_t next_vertex_ = 1;
  std::int64_t next_sample_ = 0;
  double next_vertex_t_ = 0.0;
  double next_sample_t_ = 0.0;
  std::optional<double> previous_sample_phi_;  // without its ripple
  std::optional<TurnaroundTruth> open_turnaround_;

  // What happened up to the newest step; released by run_until once before its t_end.
  GyroOutput pending_;
};

}  // namespace rlgc::sim
