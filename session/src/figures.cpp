// SPDX-License-Identifier: GPL-3.0-or-later
#include "figures.hpp"

#include <algorithm>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::session::detail {

CompensationFigures compensation_figures(const std::string& name, GyroResults& r, const GyroCompensator& g,
                                         double latitude_rad, double accuracy_rad) {
  const GyroCompensatorConfig& cfg = g.config();
  CompensationFigures f;
  f.compensator = name;
  f.estimator = cfg.estimator.kind;
  f.counters = g.counters();
  f.lost_edges = g.decoder().lost_edges();
  f.turnarounds_kept = r.turns;
  if (r.turns > 0) {
    f.latency_mean_us = 1e6 * r.latency_sum_s / static_cast<double>(r.turns);
    f.latency_max_us = 1e6 * r.latency_max_s;
  }
  if (r.truth) f.truth = r.truth->result();
  // Figures describe the steady state: the model's learning phase is left out of both.
  f.learning_s = r.learning_end_s;
  f.angle_samples = r.angles;
  f.angle_source = g.angle_source();
  f.edge_angle_windows = g.edge_angle_windows();
  f.edge_angle_dropped = g.edge_angle_dropped();
  f.edge_angle_from_cache = g.edge_fits_from_feed();
  f.pickoff_times_fitted = g.pickoff_smoother().smoothed();
  f.pickoff_times_kept = g.pickoff_smoother().kept_raw();
  f.readout = g.level_pattern().readout();
  f.readout_fits = g.level_pattern().fits();
  f.allan_uncompensated = r.allan_uncompensated.result();
  f.allan_compensated = r.allan_compensated.result();
  if (g.model().learned()) {
    f.lockin_rad_per_s = g.model().lockin_rad_per_s();
    f.beta_rad = g.model().beta_rad();
  }
  f.model_turnarounds_learned = g.model().samples();
  if (cfg.estimator.kind == EstimatorKind::model) {
    CompensationFigures::ModelHealthFigures h;
    h.learning = r.health[static_cast<std::size_t>(ModelHealth::learning)];
    h.consistent = r.health[static_cast<std::size_t>(ModelHealth::consistent)];
    h.blended = r.health[static_cast<std::size_t>(ModelHealth::blended)];
    h.fallback = r.health[static_cast<std::size_t>(ModelHealth::fallback)];
    const std::uint64_t applied = h.consistent + h.blended + h.fallback;
    if (applied > 0) h.mean_weight = r.model_weight_sum / static_cast<double>(applied);
    h.memory_turnarounds = g.model().memory_turnarounds();
    h.trend = g.model().tracking_trend();
    if (g.model().learned()) {
      for (int n = 2; n <= g.model().harmonics_in_use(); ++n) h.harmonics.push_back(g.model().harmonic_relative(n));
    }
    h.comparator_step_rad = g.corrector().comparator_step_mean_rad();
    h.comparator_step_taken_out = g.corrector().comparator_step_rad() != 0.0;
    f.model_health = h;
  }
  f.dither_freq_nominal_hz = cfg.dither_freq_hz;
  f.dither_freq_measured_hz = g.dither().freq_hz();
  f.dither_freq_recent_hz = g.dither().recent_freq_hz();
  f.dither_freq_off_nominal_hz = g.dither().off_nominal_freq_hz();
  f.dither_peak_rate_measured_rad_per_s = g.dither().peak_rate_rad_per_s();
  f.latitude_rad = latitude_rad;
  f.accuracy_rad = accuracy_rad;
  if (r.first_angle) {
    const AngleSample& first = *r.first_angle;
    const double to_deg = rad_to_deg(1.0 / (kTwoPi * cfg.k_fringes_per_rad));
    f.angle_turned_uncompensated_deg = (r.last_angle->uncompensated_rad - first.uncompensated_rad) * to_deg;
    f.angle_turned_compensated_deg = (r.last_angle->compensated_rad - first.compensated_rad) * to_deg;
    for (const AngleSample& a : r.series.points()) {
      f.angle_series.push_back({a.time_s, (a.uncompensated_rad - first.uncompensated_rad) * to_deg,
                                (a.compensated_rad - first.compensated_rad) * to_deg});
    }
  }
  return f;
}

SimulatorFigures simulator_figures(const TruthSummaryAccumulator& truth, const sim::GyroParams& p,
                                   double duration_s) {
  SimulatorFigures s;
  s.duration_s = duration_s;
  s.k_fringes_per_rad = p.k_fringes_per_rad();
  s.truth = truth.result(s.k_fringes_per_rad, p.true_dither_freq_hz());
  s.rw_theory_rad_per_rt_s = dither_random_walk_rad_per_rt_s(p.lockin_rad_per_s(), p.shape, p.perimeter_m,
                                                             p.dither_amp_rad_per_s(), p.wavelength_m);
  return s;
}

}  // namespace rlgc::session::detail
