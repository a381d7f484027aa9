// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/step_corrector.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc {
namespace {

/// Memory of the consistency statistics (turnarounds, ≈ 0.5 s at 400 Hz): the relative
/// error of a mean of squares over N is √(2/N) ≈ 7 %, and a drift is seen within a second.
constexpr double kBlendMemory_turnarounds = 400.0;
/// Comparisons needed before the check may act.
constexpr std::uint64_t kBlendWarmup_turnarounds = 100;
/// Residuals up to this multiple of the fits' own variance count as consistent. A joint fit's
/// real error exceeds its residual-based variance by 0–40 % (the lock-in tails inside its
/// window are systematic, not noise; measured against the virtual gyro's truth), and the
/// model learns most of that part: a smaller ratio would blend a sound model with its noisier
/// fits.
constexpr double kConsistencyRatio = 1.3;
/// Memory of the fits' measured honesty (turnarounds, ≈ 5 s at 400 Hz): long, since it sets
/// the scale of what the check calls disagreement; measured only while the fits follow a
/// model that surely predicts (kSurelySigma).
constexpr double kHonestyMemory_turnarounds = 4000.0;
/// Followed turnarounds needed before the measured honesty counts (the check's own memory).
constexpr std::uint64_t kHonestyWarmup_turnarounds = 400;
/// Fitted steps regress on an unbiased model's predictions with slope 1 to a few percent over
/// 400 turnarounds; one that has stopped predicting (m ≈ 0) gives anything.
constexpr double kFollowedSlope = 0.2;
/// Where the fits are far noisier than the steps, that slope's own sampling error exceeds
/// kFollowedSlope (±0.13 for fits 3.7× the steps' size, over the ≈ 800 turnarounds of the
/// check's memory), and a slope that far from 1 is no evidence against the model: provided
/// E[m·y] stands this many σ clear of zero, the tolerance widens to as many standard errors
/// of the slope. Not at kPredictsSigma: a model that predicts next to nothing against good
/// fits (its β unlearnable) passes 3σ by chance now and then, with a slope as uncertain as
/// its predictions are small. The test runs at every turnaround, an 8-hour session makes ≈ 3e4
/// independent tries of it, and at 5σ chance does not pass in any of them (at 3σ the white-
/// force dither's slope strayed past it once in 10 s).
constexpr double kSurelySigma = 5.0;
/// E[m·y] must exceed its sampling error by this many σ for the model to count as predicting.
constexpr double kPredictsSigma = 3.0;
/// Memory of the comparators' apparent step (turnarounds, ≈ 2.5 s at 400 Hz).
constexpr double kComparatorMemory_turnarounds = 2000.0;
/// The apparent step is taken out only once its mean stands this many standard errors clear
/// of zero: on clean comparators it is zero within its noise (±5e-4 rad at 28 cm), and
/// subtracting that noise, large while few turnarounds are in, cost the model 5 % (23.1× →
/// 21.9×, 30 s).
constexpr double kComparatorSigma = 4.0;

}  // namespace

double StepCorrector::fit_var_scale() const {
  // A dither that is not the smooth motion the joint fit models (one shaken by a white force,
  // in the independent simulator: validation/) leaves a misfit correlated over the window,
  // which the fit's own terms partly absorb, so its residuals miss most of what it does to the
  // step: fits 3.5× noisier than claimed, while a steady model predicted the steps to a tenth
  // of their noise. Measured
  // against the model the fits follow, that honesty then scales what the check expects of
  // them, so that their noise is not read as the model's disagreement.
  if (followed_ < kHonestyWarmup_turnarounds || !(followed_fit_var_ > 0.0)) return 1.0;
  return std::max(1.0, followed_residual_sq_ / followed_fit_var_);
}

double StepCorrector::comparator_step_rad() const {
  const double n = std::min(static_cast<double>(comparator_samples_), kComparatorMemory_turnarounds);
  if (n < 2.0) return 0.0;
  const double var = std::max(comparator_sq_ - comparator_step_rad_ * comparator_step_rad_, 0.0) / n;
  return std::abs(comparator_step_rad_) > kComparatorSigma * std::sqrt(var) ? comparator_step_rad_ : 0.0;
}

std::string_view to_string(ModelHealth h) {
  switch (h) {
    case ModelHealth::not_used: return "not used";
    case ModelHealth::learning: return "learning";
    case ModelHealth::consistent: return "consistent";
    case ModelHealth::blended: return "blended";
    case ModelHealth::fallback: return "fallback";
  }
  return "?";
}

StepCorrector::StepCorrector(double k_fringes_per_rad, const EstimatorSettings& settings,
                             const std::optional<LockinPrior>& prior)
    : settings_(settings),
      // For the other estimators the model is only a diagnostic (the learned Ω_L and β): one
      // first-order filter, not the bank.
      model_(k_fringes_per_rad, settings.forgetting,
             settings.kind == EstimatorKind::model ? LockinModelShape{settings.harmonics, settings.adaptive_memory}
                                                   : LockinModelShape{}) {
  if (prior) model_.warm_start(prior->lockin_rad_per_s, prior->beta_rad, prior->weight_turnarounds, prior->curvature_rad_per_s2);
}

StepCorrection StepCorrector::correct(const StepFit& fit, std::uint32_t reversals) {
  StepCorrection c;
  const EstimatorKind kind = settings_.kind;
  c.applied_step_rad = kind == EstimatorKind::none ? 0.0 : fit.step_rad;
  // The lock-in model learns from every joint fit (for `none` and `joint` it is only a
  // diagnostic: the learned Ω_L and β); only `model` applies its prediction.
  if (kind == EstimatorKind::paper) return c;
  const LockinRegressors x = model_.regressors(fit.vertex_phase_rad, fit.curvature_rad_per_s2, fit.phase_minimum);
  // What the model learns from, predicts and is checked against: the lock-in's part of the
  // fitted step, the comparators' apparent step taken out (comparator_step_rad_).
  double lockin_step_rad = fit.step_rad;
  if (kind == EstimatorKind::model) {
    const double polarity = fit.phase_minimum ? -1.0 : 1.0;
    lockin_step_rad = fit.step_rad - comparator_step_rad() * polarity;
    const double y = lockin_step_rad;
    // Predict before learning from this turnaround, so the correction is out of sample.
    const double predicted = model_.predict(x);
    // A chattering turnaround's fit errs far beyond what its residuals say: it is neither
    // blended in nor counted by the check.
    const bool clean = reversals <= 1;
    if (clean) {
      // The plain mean at first, then a running mean: a comparator's hysteresis is a constant
      // of the hardware (its sampling error, lock-in step / √memory, is ≈ 4e-4 rad at 28 cm).
      ++comparator_samples_;
      const double weight = 1.0 / std::min(static_cast<double>(comparator_samples_), kComparatorMemory_turnarounds);
      comparator_step_rad_ += weight * (fit.step_rad * polarity - comparator_step_rad_);
      comparator_sq_ += weight * (fit.step_rad * fit.step_rad - comparator_sq_);
    }
    if (!model_.ready(settings_.model_warmup)) {
      c.health = ModelHealth::learning;
    } else {
      c.health = ModelHealth::consistent;
      c.model_weight = 1.0;
      c.applied_step_rad = predicted;
      // A steady model that the fits follow on average (they regress on its predictions with
      // slope ≈ 1) is not what disagrees: its residuals beyond the fits' claimed noise are the
      // fits' own (detector noise: the joint fits ran 8× worse than no correction while their
      // residuals claimed a tenth of that). The check acts on a model that has had to shorten
      // its memory or take a trend and still disagrees, or that has stopped predicting.
      const double slope = prediction_sq_ > 0.0 ? product_ / prediction_sq_ : 0.0;
      // The product's own sampling error over ≈ 2·kBlendMemory effective turnarounds: a model
      // that predicts nothing leaves it at zero, within that.
      const double product_sigma = std::sqrt(prediction_sq_ * step_sq_ / (2.0 * kBlendMemory_turnarounds));
      const bool predicts = product_ > kPredictsSigma * product_sigma;
      const bool surely = product_ > kSurelySigma * product_sigma;
      // The slope's standard error: the residuals' variance over the predictions' sum of
      // squares in the same ≈ 2·kBlendMemory turnarounds.
      const double slope_sigma =
          prediction_sq_ > 0.0 ? std::sqrt(residual_sq_ / (prediction_sq_ * 2.0 * kBlendMemory_turnarounds)) : 0.0;
      const double slope_tolerance = surely ? std::max(kFollowedSlope, kSurelySigma * slope_sigma) : kFollowedSlope;
      const bool followed = model_.steady() && predicts && std::abs(slope - 1.0) < slope_tolerance;
      if (followed && clean && surely) {
        constexpr double kHonestyDecay = 1.0 - 1.0 / kHonestyMemory_turnarounds;
        const double weight = std::max(1.0 - kHonestyDecay, 1.0 / static_cast<double>(++followed_));
        followed_residual_sq_ += weight * (residual_sq_ - followed_residual_sq_);
        followed_fit_var_ += weight * (fit_var_ - followed_fit_var_);
      }
      // The fits' variance as the check takes it: what they claim, scaled by how far they
      // have been measured to exceed it.
      const double fit_var = fit_var_ * fit_var_scale();
      if (settings_.consistency_check && clean && !followed && compared_ >= kBlendWarmup_turnarounds &&
          fit_var > 0.0) {
        const double excess = residual_sq_ - kConsistencyRatio * fit_var;
        if (excess > 0.0) {
          const double prediction_var = residual_sq_ - fit_var;
          const double step_var = std::max(step_sq_ - fit_var, 0.0);
          if (step_var < prediction_var) {
            // No correction beats the model: the fit alone, weighted by its signal-to-noise.
            c.health = ModelHealth::fallback;
            c.model_weight = 0.0;
            c.applied_step_rad = y * step_var / (step_var + fit_var);
          } else {
            const double gain = excess / (excess + fit_var);
            c.health = ModelHealth::blended;
            c.model_weight = 1.0 - gain;
            c.applied_step_rad = predicted + gain * (y - predicted);
          }
        }
      }
    }
    // The check's statistics start halfway through the warm-up. A model of a few turnarounds
    // predicts nothing yet, and its residuals, kept for ≈ kBlendMemory turnarounds, made the
    // check fall back to the fits just as the model took over: in the first 0.1 s after the
    // warm-up, residual RMS 2.8e-3 rad on ideal comparators where the model alone made
    // 1.6e-3, and 3.0e-2 (worse than no correction) with 2 % noise and 3 % hysteresis where
    // it made 1.0e-2. From halfway, the default warm-up (200) has kBlendWarmup comparisons in
    // when it ends, so a model that cannot follow the gyro is still caught at once.
    if (model_.ready(settings_.model_warmup / 2) && clean) {
      constexpr double kDecay = 1.0 - 1.0 / kBlendMemory_turnarounds;
      const double r = y - predicted;
      if (std::isfinite(fit.step_var_rad2)) fit_var_ = kDecay * fit_var_ + (1.0 - kDecay) * fit.step_var_rad2;
      residual_sq_ = kDecay * residual_sq_ + (1.0 - kDecay) * r * r;
      step_sq_ = kDecay * step_sq_ + (1.0 - kDecay) * y * y;
      prediction_sq_ = kDecay * prediction_sq_ + (1.0 - kDecay) * predicted * predicted;
      product_ = kDecay * product_ + (1.0 - kDecay) * predicted * y;
      ++compared_;
    }
  }
  model_.update(x, lockin_step_rad);
  return c;
}

}  // namespace rlgc
