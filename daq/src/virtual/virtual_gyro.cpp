// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/virtual_gyro.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/angle_series.hpp"
#include "rlgc/daq/virtual/phase_segment.hpp"

namespace rlgc::sim {
namespace {

// Independent streams per purpose, so turning one feature on does not reshuffle the others.
enum class Stream : std::uint64_t {
  dither = 1,
  detector = 2,
  rate_noise = 3,
  start_phase = 4,
  lockin_walk = 5,
  beta_walk = 6
};

std::uint64_t stream_seed(std::uint64_t seed, std::size_t index, Stream s) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32U),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(s)};
  std::array<std::uint32_t, 2> out{};
  seq.generate(out.begin(), out.end());
  return (std::uint64_t{out[0]} << 32U) | out[1];
}

double start_phase(std::uint64_t seed, std::size_t index) {
  std::mt19937_64 rng(stream_seed(seed, index, Stream::start_phase));
  return std::uniform_real_distribution<double>(0.0, kTwoPi)(rng);
}

// Series coefficients as multiplications: x / 6.0 is a division the compiler must keep.
constexpr double kInv6 = 1.0 / 6.0;
constexpr double kInv12 = 1.0 / 12.0;
constexpr double kInv20 = 1.0 / 20.0;
constexpr double kInv30 = 1.0 / 30.0;
constexpr double kInv42 = 1.0 / 42.0;
constexpr double kInv56 = 1.0 / 56.0;

/// sin(θ + δ) from sin θ and cos θ for a small δ, to fourth order.
inline double sin_shifted(double sin_theta, double cos_theta, double delta) {
  const double d2 = delta * delta;
  return sin_theta * (1.0 - 0.5 * d2 * (1.0 - d2 * kInv12)) + cos_theta * delta * (1.0 - d2 * kInv6);
}

/// End-node weight / h of the three-node rule (nodes 0, h/2, h) that is exact for 1, cos and
/// sin of the beat, where y is the beat's phase advance over half a step:
/// w_end = h·(1 − sin y / y)/(2·(1 − cos y)). It is Simpson's 1/6 as y → 0 (then RK4 exactly);
/// below y = 0.05 the series 1/6 + y²/180 + y⁴/5040 (error < 1e-13) avoids cancellation.
inline double beat_fitted_end_weight(double y, double sin_y, double cos_y) {
  constexpr double kSeriesBelow = 0.05;
  const double y2 = y * y;
  constexpr double kInv180 = 1.0 / 180.0;
  constexpr double kInv5040 = 1.0 / 5040.0;
  if (std::abs(y) < kSeriesBelow) return kInv6 + y2 * kInv180 + y2 * y2 * kInv5040;
  return (y - sin_y) / (2.0 * y * (1.0 - cos_y));
}

/// (sin, cos) of θ + δ from those of θ, for a small δ: the dither's ω·h of one step, the
/// curvature's part of a step's advance of θ, the corrector's change of φ. The Taylor series
/// of sin δ and cos δ to δ⁷ errs by < δ⁹/9! (< 1e-17 for δ < 0.05); a larger δ (a dither far
/// faster than 400 Hz, a sharp turnaround at a long step) takes sincos.
inline void rotate(double s, double c, double delta, double& s_out, double& c_out) {
  constexpr double kSeriesLimit = 0.05;
  double sd = 0.0;
  double cd = 0.0;
  if (std::abs(delta) < kSeriesLimit) {
    const double d2 = delta * delta;
    sd = delta * (1.0 - d2 * kInv6 * (1.0 - d2 * kInv20 * (1.0 - d2 * kInv42)));
    cd = 1.0 - d2 * 0.5 * (1.0 - d2 * kInv12 * (1.0 - d2 * kInv30 * (1.0 - d2 * kInv56)));
  } else {
    sd = std::sin(delta);
    cd = std::cos(delta);
  }
  s_out = s * cd + c * sd;
  c_out = c * cd - s * sd;
}

/// Newton steps for the vertex time: the twin's rate is a smooth sinusoid there.
constexpr int kVertexNewtonIterations = 6;

/// The lock-in ripple's series in ε/ψ̇ is used where ε/|ψ̇| stays below this (at a peak-rate
/// sample it is Ω_L/Ω_d, 5e-4 at the defaults); beyond it, where the gyro is near locking
/// even at the peak rate, no ripple is taken out.
constexpr double kRippleSeriesReach = 0.1;

template <typename Out>
void release_before(std::vector<Out>& pending, std::vector<Out>& out, double t_end_s,
                    double Out::*time) {
  auto split = std::partition_point(pending.begin(), pending.end(),
                                    [&](const Out& x) { return x.*time < t_end_s; });
  out.insert(out.end(), pending.begin(), split);
  pending.erase(pending.begin(), split);
}

}  // namespace

VirtualGyro::VirtualGyro(const GyroParams& params, std::uint64_t seed, std::size_t index)
    : params_(params),
      index_(index),
      k_(params.k_fringes_per_rad()),
      input_rate_(params.input_rate_rad_per_s()),
      dither_angle0_(0.0),
      psi_init_(start_phase(seed, index)),
      walk_sigma_(kTwoPi * k_ * deg_per_rt_h_to_rad_per_rt_s(params.rate_noise_deg_per_rt_h)),
      dither_(params.true_dither_freq_hz(), params.dither_amp_rad_per_s(), params.dither_noise,
              stream_seed(seed, index, Stream::dither), params.dither_distortion,
              Dither::Warmup{params.dither_warmup_hz, params.warmup_time_s}),
      lockin_walk_(params.lockin_walk_per_rt_s, stream_seed(seed, index, Stream::lockin_walk)),
      beta_walk_(params.beta_walk_rad_per_rt_s, stream_seed(seed, index, Stream::beta_walk)),
      comparators_(params.detector, psi_init_, stream_seed(seed, index, Stream::detector)),
      rng_(stream_seed(seed, index, Stream::rate_noise)) {
  if (const std::string why = validate(params); !why.empty()) throw std::invalid_argument(why);
  double highest_order = 1.0;
  for (const LockinHarmonic& h : params.lockin_harmonics) {
    highest_order = std::max(highest_order, static_cast<double>(h.order));
  }
  max_phase_step_rad_ = params.integrator.max_phase_step_rad / highest_order;
  // Ω_L and β without drift, warm-up or walk are the same doubles at every time: taken once
  // from the formulas (the flags are still true here), which each stage of every step had
  // evaluated.
  gain_fixed_ = lockin_gain(0.0);
  beta_fixed_ = beta(0.0);
  gain_varies_ = params.lockin_drift != 0.0 || params.lockin_warmup != 0.0 || lockin_walk_.active();
  beta_varies_ = params.beta_drift_rad_per_s != 0.0 || params.beta_warmup_rad != 0.0 || beta_walk_.active();
  dither_angle0_ = dither_.at(0.0).angle_rad;
  const Twin tw = twin(0.0, 0.0);
  twin_rate_ = tw.rate_rad_per_s;
  psi_ = psi_init_;
  reset_theta();
  f_ = -lockin_gain(0.0) * (sin_theta_ + harmonics(psi_, 0.0));
  next_vertex_t_ = vertex_time(next_vertex_);
  next_sample_t_ = sample_time(next_sample_);
}

VirtualGyro::Twin VirtualGyro::twin(double t_s, double walk_rad) const {
  return twin(t_s, walk_rad, dither_.at(t_s));
}

void VirtualGyro::reset_dither_rotor() {
  const double cycles = dither_.cycles(t_);
  const double wt = kTwoPi * (cycles - std::floor(cycles));
  rotor_sin_ = std::sin(wt);
  rotor_cos_ = std::cos(wt);
}

void VirtualGyro::reset_theta() {
  beta_ = beta(t_);
  sin_theta_ = std::sin(psi_ + beta_);
  cos_theta_ = std::cos(psi_ + beta_);
}

double VirtualGyro::twin_phase(double t_s, double walk_rad, double dither_angle_rad) const {
  return psi_init_ + kTwoPi * k_ * (input_rate_ * t_s + dither_angle_rad - dither_angle0_) + walk_rad;
}

VirtualGyro::Twin VirtualGyro::twin(double t_s, double walk_rad, const DitherState& d) const {
  const double gain = kTwoPi * k_;
  return Twin{twin_phase(t_s, walk_rad, d.angle_rad), gain * (input_rate_ + d.rate_rad_per_s),
              gain * d.accel_rad_per_s2};
}

double VirtualGyro::lockin_gain(double t_s) const {
  if (!gain_varies_) return gain_fixed_;
  double factor = 1.0;
  if (params_.lockin_drift != 0.0) {
    factor += params_.lockin_drift * std::sin(kTwoPi * t_s / params_.drift_period_s);
  }
  if (params_.lockin_warmup != 0.0) {
    factor += params_.lockin_warmup * -std::expm1(-t_s / params_.warmup_time_s);
  }
  if (lockin_walk_.active()) factor += lockin_walk_.at(t_s);
  return kTwoPi * k_ * params_.lockin_rad_per_s() * factor;
}

double VirtualGyro::beta(double t_s) const {
  if (!beta_varies_) return beta_fixed_;
  double b = params_.beta_rad + params_.beta_drift_rad_per_s * t_s;
  if (params_.beta_warmup_rad != 0.0) b += params_.beta_warmup_rad * -std::expm1(-t_s / params_.warmup_time_s);
  if (beta_walk_.active()) b += beta_walk_.at(t_s);
  return b;
}

double VirtualGyro::harmonics(double psi_rad, double t_s) const {
  if (params_.lockin_harmonics.empty()) return 0.0;
  // The harmonics' phases drift with the fundamental's (one coupling, one path length).
  const double drift = beta(t_s) - params_.beta_rad;
  double sum = 0.0;
  for (const LockinHarmonic& h : params_.lockin_harmonics) {
    sum += h.relative * std::sin(static_cast<double>(h.order) * psi_rad + h.phase_rad + drift);
  }
  return sum;
}

double VirtualGyro::vertex_time(std::int64_t turnaround) const {
  double t = dither_.warms_up() ? dither_.time_of_cycles(0.5 * static_cast<double>(turnaround))
                                : static_cast<double>(turnaround) * dither_.half_period_s();
  for (int i = 0; i < kVertexNewtonIterations; ++i) {
    const DitherState d = dither_.at(t);
    t -= (input_rate_ + d.rate_rad_per_s) / d.accel_rad_per_s2;
  }
  return t;
}

double VirtualGyro::sample_time(std::int64_t sample) const {
  if (dither_.warms_up()) return dither_.time_of_cycles(static_cast<double>(2 * sample + 1) * 0.25);
  return static_cast<double>(2 * sample + 1) * 0.25 * dither_.period_s();
}

void VirtualGyro::step() {
  const IntegratorSettings& ctl = params_.integrator;
  const double next_node = std::min(next_vertex_t_, next_sample_t_);
  const double rate = std::abs(twin_rate_ + f_);
  double h = std::min(ctl.max_time_step_s, rate > 0.0 ? max_phase_step_rad_ / rate : ctl.max_time_step_s);
  // Land on the node without leaving a sliver of a step before it.
  const double to_node = next_node - t_;
  if (to_node <= h) {
    h = to_node;
  } else if (to_node < 2.0 * h) {
    h = 0.5 * to_node;
  }
  const bool at_node = h == to_node;
  const double t1 = at_node ? next_node : t_ + h;

  const double d_walk = walk_sigma_ > 0.0 ? walk_sigma_ * std::sqrt(h) * normal_(rng_) : 0.0;
  const double walk_rate = walk_sigma_ > 0.0 ? d_walk / h : 0.0;
  const double w = dither_.omega_rad_per_s();
  double sin_mid = 0.0;
  double cos_mid = 0.0;
  double sin_end = 0.0;
  double cos_end = 0.0;
  const bool warms = dither_.warms_up();
  rotate(rotor_sin_, rotor_cos_, warms ? dither_.phase_advance_rad(t_, 0.5 * h) : 0.5 * w * h, sin_mid, cos_mid);
  rotate(rotor_sin_, rotor_cos_, warms ? dither_.phase_advance_rad(t_, h) : w * h, sin_end, cos_end);
  const double t_mid = t_ + 0.5 * h;
  const double psi_twin_mid = twin_phase(t_mid, walk_ + 0.5 * d_walk, dither_.angle_at(t_mid, cos_mid));
  // The step's end needs the twin's phase and rate, not its acceleration.
  const Twin end = twin(t1, walk_ + d_walk, dither_.angle_rate_at(t1, sin_end, cos_end));
  const double beta_mid = beta(t_ + 0.5 * h);
  const double beta_end = beta(t1);
  const double gain_mid = lockin_gain(t_ + 0.5 * h);
  const double gain_end = lockin_gain(t1);

  // RK4 on φ with weights fitted to the beat (see docs/virtual-gyro.md). The four stages
  // differ in φ only by tiny amounts (|δ| ≤ h·|Δk| ≈ 4e-3 rad), so each time node takes θ
  // predicted with k1, and every stage shifts it by the angle-addition series to δ⁴ (error
  // < δ⁵/120 < 1e-14). θ at the nodes is reached from θ at the step start by rotation:
  // sin and cos of the half step's advance y (below ~1 rad: sincos_of_advance's series; the
  // second half's advance differs from it by the curvature only, a small angle taken by
  // series), instead of a sincos of each node's θ, whose argument grows without bound.
  const double k1 = f_;
  const double arg_mid = psi_twin_mid + phi_ + 0.5 * h * k1 + beta_mid;
  const double arg_end = end.psi_rad + phi_ + h * k1 + beta_end;
  const double y = arg_mid - (psi_ + beta_);
  double sin_y = 0.0;
  double cos_y = 0.0;
  sincos_of_advance(y, sin_y, cos_y);
  const double s2 = sin_theta_ * cos_y + cos_theta_ * sin_y;
  const double c2 = cos_theta_ * cos_y - sin_theta_ * sin_y;
  double sin_adv = 0.0;
  double cos_adv = 0.0;
  rotate(2.0 * sin_y * cos_y, (cos_y - sin_y) * (cos_y + sin_y), (arg_end - arg_mid) - y, sin_adv, cos_adv);
  const double s_end = sin_theta_ * cos_adv + cos_theta_ * sin_adv;
  const double c_end = cos_theta_ * cos_adv - sin_theta_ * sin_adv;
  // Harmonics (when there are any) are evaluated at each stage's own phase.
  const bool harmonic = !params_.lockin_harmonics.empty();
  const double psi_mid_pred = arg_mid - beta_mid;
  const double k2 = -gain_mid * (s2 + (harmonic ? harmonics(psi_mid_pred, t_mid) : 0.0));
  const double k3 = -gain_mid * (sin_shifted(s2, c2, 0.5 * h * (k2 - k1)) +
                                 (harmonic ? harmonics(psi_mid_pred + 0.5 * h * (k2 - k1), t_mid) : 0.0));
  const double k4 = -gain_end * (sin_shifted(s_end, c_end, h * (k3 - k1)) +
                                 (harmonic ? harmonics(arg_end - beta_end + h * (k3 - k1), t1) : 0.0));
  // The weights are fitted to the forcing's half-step phase advance y. (Fitting to
  // (θ(t1) − θ(t0))/2 instead was measured and is slightly worse.)
  const double w_end = h * beat_fitted_end_weight(y, sin_y, cos_y);
  const double w_mid = h - 2.0 * w_end;
  const double phi1 = phi_ + w_end * (k1 + k4) + 0.5 * w_mid * (k2 + k3);
  const double psi1 = end.psi_rad + phi1;
  const double delta_end = phi1 - (phi_ + h * k1);
  double sin_theta1 = 0.0;
  double cos_theta1 = 0.0;
  rotate(s_end, c_end, delta_end, sin_theta1, cos_theta1);
  const double f1 = -gain_end * (sin_theta1 + (harmonic ? harmonics(psi1, t1) : 0.0));

  const PhaseSegment segment(t_, h, psi_, twin_rate_ + walk_rate + f_, psi1,
                             end.rate_rad_per_s + walk_rate + f1);
  comparators_.process(segment, pending_.edges);

  t_ = t1;
  phi_ = phi1;
  f_ = f1;
  walk_ += d_walk;
  twin_rate_ = end.rate_rad_per_s;
  psi_ = psi1;
  rotor_sin_ = sin_end;
  rotor_cos_ = cos_end;
  beta_ = beta_end;
  sin_theta_ = sin_theta1;
  cos_theta_ = cos_theta1;
  ++steps_;

  if (at_node) {
    reset_dither_rotor();
    reset_theta();
    if (next_node == next_vertex_t_) {
      on_vertex();
    } else {
      on_sample();
    }
  }
}

void VirtualGyro::on_vertex() {
  const Twin tw = twin(t_, walk_);
  TurnaroundTruth turn;
  turn.gyro = index_;
  turn.time_s = t_;
  turn.phase_minimum = tw.accel_rad_per_s2 > 0.0;
  turn.vertex_phase_rad = psi_;
  turn.curvature_rad_per_s2 = std::abs(tw.accel_rad_per_s2);
  const double lockin = lockin_gain(t_) / (kTwoPi * k_);
  turn.fresnel_step_rad = fresnel_turnaround_step_rad(k_, lockin, beta(t_), psi_, turn.curvature_rad_per_s2,
                                                      turn.phase_minimum);
  // Each harmonic's part: the same stationary-phase integral at n·ψ_v and curvature n·a.
  const double drift = beta(t_) - params_.beta_rad;
  for (const LockinHarmonic& hm : params_.lockin_harmonics) {
    const auto n = static_cast<double>(hm.order);
    turn.fresnel_step_rad +=
        fresnel_turnaround_step_rad(k_, lockin * hm.relative, hm.phase_rad + drift, n * psi_,
                                    n * turn.curvature_rad_per_s2, turn.phase_minimum);
  }
  open_turnaround_ = turn;
  ++next_vertex_;
  next_vertex_t_ = vertex_time(next_vertex_);
}

double VirtualGyro::lockin_ripple_rad() const {
  // Away from a turnaround dφ/dt = −ε·(sin θ + Σ h_n·sin(nψ + β_n)) integrates by parts to
  // ε·(cos θ + Σ h_n·cos(nψ + β_n)/n)/ψ̇ plus a part that changes only slowly (the steps, the
  // pulling −ε²/(2ψ̇)); the neglected terms are of order (ε/ψ̇)², 2.5e-7 rad at the defaults.
  // θ̇ = ψ̇ + β̇, and β̇ is below 1e-9 of ψ̇ at any drift a gyro has.
  const double rate = twin_rate_ + f_;
  const double gain = lockin_gain(t_);
  if (!(std::abs(gain) < kRippleSeriesReach * std::abs(rate))) return 0.0;
  double sum = cos_theta_;
  if (!params_.lockin_harmonics.empty()) {
    const double drift = beta(t_) - params_.beta_rad;
    for (const LockinHarmonic& h : params_.lockin_harmonics) {
      const auto n = static_cast<double>(h.order);
      sum += h.relative * std::cos(n * psi_ + h.phase_rad + drift) / n;
    }
  }
  return gain * sum / rate;
}

void VirtualGyro::on_sample() {
  if (params_.pickoff) {
    // The pick-off sees the dither angle: it crosses zero upward at even samples.
    pending_.edges.push_back(AnalogEdge{t_, SignalRole::pickoff,
                                        next_sample_ % 2 == 0 ? Edge::rising : Edge::falling});
  }
  // The truth is the phase error without its lock-in ripple (truth.hpp says why).
  const double mean_phi = phi_ - lockin_ripple_rad();
  pending_.error_samples.push_back(ErrorSample{index_, t_, -mean_phi});
  if (open_turnaround_ && previous_sample_phi_) {
    open_turnaround_->true_step_rad = mean_phi - *previous_sample_phi_;
    pending_.turnarounds.push_back(*open_turnaround_);
  }
  open_turnaround_.reset();
  previous_sample_phi_ = mean_phi;
  ++next_sample_;
  next_sample_t_ = sample_time(next_sample_);
}

void VirtualGyro::run_until(double t_end_s, GyroOutput& out) {
  while (t_ < t_end_s) step();
  release_before(pending_.edges, out.edges, t_end_s, &AnalogEdge::time_s);
  release_before(pending_.turnarounds, out.turnarounds, t_end_s, &TurnaroundTruth::time_s);
  release_before(pending_.error_samples, out.error_samples, t_end_s, &ErrorSample::time_s);
}

}  // namespace rlgc::sim
