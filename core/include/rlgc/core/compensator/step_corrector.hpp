// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What is subtracted at a turnaround, given its fit: the estimator's decision, shared by the
// live compensator and calibration's refits so that both apply exactly the same steps.
//
// `model` predicts the step from the learned lock-in constants (lockin_model.hpp). Its
// consistency check compares, over the last few hundred turnarounds, the model's
// out-of-sample residuals (fitted step − prediction) with the fits' own noise (each joint
// fit's variance from its residuals): a model that matches the gyro leaves residuals no larger
// than the fits' noise. When they are larger, the prediction's own error variance
// P ≈ E[r²] − E[σ²_fit] is known, and the applied step becomes the variance-weighted blend
// of prediction and fit, m + P/(P + σ²)·(y − m); if even no correction would do better than
// the model (the steps' own spread below P), the fit is shrunk toward zero by its
// signal-to-noise, so the compensator steps back towards uncompensated and says so.
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"

namespace rlgc {

/// Known lock-in constants to start the model from (a calibrated profile): it predicts from
/// the first turnaround, and the prior fades like `weight_turnarounds` old turnarounds.
struct LockinPrior {
  double lockin_rad_per_s = 0.0;
  double beta_rad = 0.0;
  double weight_turnarounds = 2000.0;
  /// |d²ψ/dt²| of a typical turnaround: sets how much each prior turnaround weighs.
  double curvature_rad_per_s2 = 0.0;
};

/// How far the model's predictions are trusted at a turnaround.
enum class ModelHealth : std::uint8_t {
  not_used,    ///< not the model estimator
  learning,    ///< still learning: the fit is applied
  consistent,  ///< residuals within the fits' noise: the prediction is applied
  blended,     ///< the model disagrees with the fits: prediction and fit blended by variance
  fallback,    ///< the model is worse than no correction: the fit, shrunk toward zero
};
std::string_view to_string(ModelHealth h);

struct StepCorrection {
  double applied_step_rad = 0.0;
  ModelHealth health = ModelHealth::not_used;
  /// Weight of the model's prediction in the applied step (1: the prediction alone); NaN
  /// when the model does not apply.
  double model_weight = std::numeric_limits<double>::quiet_NaN();
};

class StepCorrector {
 public:
  StepCorrector(double k_fringes_per_rad, const EstimatorSettings& settings, const std::optional<LockinPrior>& prior);

  /// The step to subtract at a turnaround whose fit is `fit` (fit.ok); learns from it.
  /// `reversals` > 1: comparator chatter was merged into the turnaround, and its fit's
  /// residuals do not tell its error (the check neither judges by it nor blends it).
  StepCorrection correct(const StepFit& fit, std::uint32_t reversals = 1);

  [[nodiscard]] const LockinModel& model() const { return model_; }
  /// The comparators' apparent step (rad) at a phase maximum, its negative at a minimum, as
  /// taken out of the fitted steps (model estimator only; 0 until it stands clear of its
  /// noise; see comparator_step_rad_).
  [[nodiscard]] double comparator_step_rad() const;
  /// The running mean it is judged by (nullopt before two clean turnarounds).
  [[nodiscard]] std::optional<double> comparator_step_mean_rad() const {
    return comparator_samples_ >= 2 ? std::optional<double>(comparator_step_rad_) : std::nullopt;
  }

  /// Whether the next turnaround's joint fit should also fit a second lock-in harmonic's
  /// ripple: once the model's bank has chosen to carry harmonics. Unmodelled, that ripple
  /// makes the fits under-read the harmonic's step (h₂ learned 0.23 for a true 0.30) and the
  /// model learns it short; fitted on a gyro without it, the two unknowns only add noise.
  [[nodiscard]] bool fit_second_harmonic() const {
    return settings_.kind == EstimatorKind::model && settings_.adaptive_memory &&
           model_.ready(settings_.model_warmup) && model_.harmonics_in_use() >= 2;
  }

 private:
  EstimatorSettings settings_;
  LockinModel model_;
  // Running means over the last kBlendMemory turnarounds: the fits' variance, the squared
  // out-of-sample residual of the prediction, the squared fitted step.
  double fit_var_ = 0.0;
  double residual_sq_ = 0.0;
  double step_sq_ = 0.0;
  // And of m² and y·m (m the prediction, y the fitted step).
  double prediction_sq_ = 0.0;
  double product_ = 0.0;
  std::uint64_t compared_ = 0;
  // While the fits follow a steady model, their residuals against it are their own real
  // error: running means (over kHonestyMemory turnarounds) of that squared residual and of
  // the variance the fits claim, and how many turnarounds they rest on (see fit_var_scale).
  double followed_residual_sq_ = 0.0;
  double followed_fit_var_ = 0.0;
  std::uint64_t followed_ = 0;
  /// How much more the fits err than their residuals claim (in variance), as measured
  /// against a model they follow; 1 until measured, and where they claim more.
  [[nodiscard]] double fit_var_scale() const;
  // A comparator with hysteresis switches late by ε = asin(t) in the direction of travel (t
  // its switching threshold over the amplitude, the virtual gyro's --hysteresis),
  // so the levels read ψ − ε·sign(ψ̇): every turnaround shows an apparent step of ±2ε, + at
  // a phase maximum, − at a minimum, which the lock-in model cannot take (its regressors
  // average to zero at either polarity; so do the true steps). Learned as the running mean
  // of step·polarity and taken out of what the model learns from, predicts and is checked
  // against: the applied step is the lock-in's alone (the comparators' part alternates and
  // cancels over every dither cycle). 5 % hysteresis: ±0.1 rad, six times a 28 cm gyro's
  // lock-in step; unmodelled it left the model at 1.24×.
  double comparator_step_rad_ = 0.0;  // the running mean of step·polarity
  double comparator_sq_ = 0.0;        // … and of step²
  std::uint64_t comparator_samples_ = 0;
};

}  // namespace rlgc
