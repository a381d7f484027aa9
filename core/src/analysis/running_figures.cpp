// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/running_figures.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "rlgc/core/units.hpp"

namespace rlgc {
AnglePhase::AnglePhase(double k_fringes_per_rad, bool compensated, PhaseStore& out)
    : to_angle_(1.0 / (kTwoPi * k_fringes_per_rad)), compensated_(compensated), out_(out) {}

bool AnglePhase::resumes_at(const AngleSample& from) const {
  if (contiguous_ || intervals_ == 0) return true;
  const double intervals = (from.time_s - last_end_s_) / tau0_s();
  const double whole = std::round(intervals);
  if (std::abs(intervals - whole) > kParityTolerance) return true;
  return std::fmod(whole, 2.0) == 0.0;
}

void AnglePhase::add(const AngleSample& s) {
  const bool usable = have_previous_ && !s.after_reset && previous_.time_s >= start_s_ && s.time_s > previous_.time_s;
  const bool take = usable && resumes_at(previous_);
  if (usable && !take) ++parity_skips_;
  if (take) {
    if (intervals_ == 0) {
      out_.append(0.0);
      first_taken_s_ = previous_.time_s;
    }
    const double d = compensated_ ? s.compensated_rad - previous_.compensated_rad
                                  : s.uncompensated_rad - previous_.uncompensated_rad;
    const double dt = s.time_s - previous_.time_s;
    rate_sum_rad_per_s_ += d * to_angle_ / dt;
    out_.append(rate_sum_rad_per_s_);
    dt_sum_s_ += dt;
    ++intervals_;
    last_end_s_ = s.time_s;
  }
  contiguous_ = take;
  previous_ = s;
  have_previous_ = true;
}

void AnglePhase::set_start(double start_s) {
  if (!(start_s > start_s_)) return;
  start_s_ = start_s;
  // A compensator hands on a turnaround's record before any angle sample after it, so a
  // later start never excludes what was taken; should it, the series starts again.
  if (intervals_ > 0 && first_taken_s_ < start_s_) {
    out_.clear();
    rate_sum_rad_per_s_ = 0.0;
    dt_sum_s_ = 0.0;
    intervals_ = 0;
    contiguous_ = false;
    restarted_ = true;
  }
}

double AnglePhase::tau0_s() const { return intervals_ > 0 ? dt_sum_s_ / static_cast<double>(intervals_) : 0.0; }

bool AnglePhase::take_restart() { return std::exchange(restarted_, false); }

AngleAllan::AngleAllan(double k_fringes_per_rad, bool compensated, std::unique_ptr<PhaseStore> store)
    : store_(std::move(store)), phase_(k_fringes_per_rad, compensated, *store_), allan_(*store_) {}

void AngleAllan::update(std::size_t catch_up_limit) {
  if (phase_.take_restart()) allan_.reset();
  allan_.update(catch_up_limit);
}

AllanResult AngleAllan::result(std::size_t catch_up_limit) {
  update(catch_up_limit);
  AllanResult r;
  if (phase_.intervals() < AnglePhase::kMinIntervals) return r;
  r.tau0_s = phase_.tau0_s();
  r.samples = phase_.intervals();
  r.curve = curve_of_rate_sums(allan_.curve(1.0), r.tau0_s);
  r.noise = fit_noise_terms(r.curve);
  return r;
}

std::vector<AllanPoint> curve_of_rate_sums(std::vector<AllanPoint> curve, double tau0_s) {
  for (AllanPoint& p : curve) {
    p.tau_s = static_cast<double>(p.m) * tau0_s;
    p.tdev *= tau0_s;  // τ·MDEV/√3 with τ = m·τ0, computed with τ = m
  }
  return curve;
}

void RunningCorrelation::add(double a, double b) {
  ++n_;
  const double n = static_cast<double>(n_);
  const double da = a - mean_a_;
  const double db = b - mean_b_;
  mean_a_ += da / n;
  mean_b_ += db / n;
  m2_a_ += da * (a - mean_a_);
  m2_b_ += db * (b - mean_b_);
  c_ab_ += da * (b - mean_b_);
}

double RunningCorrelation::value() const {
  if (n_ < 2 || !(m2_a_ > 0.0) || !(m2_b_ > 0.0)) return 0.0;
  return c_ab_ / std::sqrt(m2_a_ * m2_b_);
}

TruthMatcher::TruthMatcher(double k_fringes_per_rad, double dither_freq_hz)
    : k_(k_fringes_per_rad), dither_freq_hz_(dither_freq_hz), tolerance_s_(0.25 * 0.5 / dither_freq_hz) {}

void TruthMatcher::add_turns(std::span<const TurnaroundRecord> turns) {
  for (const TurnaroundRecord& t : turns) {
    if (t.learning && t.time_s > learning_end_s_) {
      learning_end_s_ = t.time_s;
      // Every true turnaround taken so far lies before this one (it was taken once a record
      // past it had come): all belong to the learning phase after all.
      if (steady_taken_ > 0) restart_steady();
    }
    turns_.push_back(Turn{t.time_s, t.applied_step_rad, t.estimated});
    newest_turn_s_ = t.time_s;
    any_turn_ = true;
  }
  match(false);
}

void TruthMatcher::add_truth(std::span<const TurnaroundTruth> truth) {
  truth_.insert(truth_.end(), truth.begin(), truth.end());
  match(false);
}

void TruthMatcher::finish() { match(true); }

void TruthMatcher::match(bool all) {
  while (!truth_.empty() && (all || (any_turn_ && newest_turn_s_ > truth_.front().time_s + tolerance_s_))) {
    const TurnaroundTruth t = truth_.front();
    truth_.pop_front();
    while (!turns_.empty() && turns_.front().time_s < t.time_s - tolerance_s_) turns_.pop_front();
    if (!turns_.empty() && std::abs(turns_.front().time_s - t.time_s) <= tolerance_s_) {
      const Turn found = turns_.front();
      turns_.pop_front();
      take(t, &found);
    } else {
      take(t, nullptr);
    }
  }
  if (truth_.empty()) {
    while (!turns_.empty() && turns_.front().time_s < newest_turn_s_ - kMatchHorizon_s) turns_.pop_front();
  }
}

void TruthMatcher::take(const TurnaroundTruth& t, const Turn* found) {
  ++truth_turnarounds_;
  if (t.time_s <= learning_end_s_ + tolerance_s_) {
    ++learning_;
    return;
  }
  ++steady_taken_;
  raw_.add(t.true_step_rad);
  if (found != nullptr) {
    ++matched_;
    residual_.add(t.true_step_rad - found->applied_step_rad);
    if (found->estimated) {
      corr_.add(found->applied_step_rad, t.true_step_rad);
      sxy_ += found->applied_step_rad * t.true_step_rad;
      sxx_ += t.true_step_rad * t.true_step_rad;
    }
  } else {
    residual_.add(t.true_step_rad);
  }
}

void TruthMatcher::restart_steady() {
  learning_ += steady_taken_;
  steady_taken_ = 0;
  matched_ = 0;
  raw_ = {};
  residual_ = {};
  corr_ = {};
  sxy_ = 0.0;
  sxx_ = 0.0;
}

TruthComparison TruthMatcher::result() const {
  TruthComparison c;
  c.truth_turnarounds = truth_turnarounds_;
  c.matched = matched_;
  c.learning = learning_;
  c.rw_uncompensated_rad_per_rt_s = raw_.rad_per_rt_s(k_, dither_freq_hz_);
  c.rw_compensated_rad_per_rt_s = residual_.rad_per_rt_s(k_, dither_freq_hz_);
  c.step_corr = corr_.value();
  c.step_slope = sxx_ > 0.0 ? sxy_ / sxx_ : 0.0;
  return c;
}

}  // namespace rlgc
