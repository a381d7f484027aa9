// SPDX-License-Identifier: GPL-3.0-or-later
#include "figures.hpp"

#include <algorithm>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::session::detail {

CompensationFigures compensation_figures(const std::string& name, const GyroResults& r,
                                         std::span<const TurnaroundTruth> truth, const GyroCompensator& g,
                                         double latitude_rad, double accuracy_rad) {
  const GyroCompensatorConfig& cfg = g.config();
  CompensationFigures f;
  f.compensator = name;
  f.estimator = cfg.estimator.kind;
  f.counters = g.counters();
  f.lost_edges = g.decoder().lost_edges();
  f.turnarounds_kept = r.turns.size();
  if (!r.turns.empty()) {
    double sum = 0.0;
    double max = 0.0;
    for (const TurnaroundRecord& t : r.turns) {
      sum += t.known_at_s - t.time_s;
      max = std::max(max, t.known_at_s - t.time_s);
    }
    f.latency_mean_us = 1e6 * sum / static_cast<double>(r.turns.size());
    f.latency_max_us = 1e6 * max;
  }
  if (!truth.empty()) f.truth = compare_with_truth(r.turns, truth, cfg.k_fringes_per_rad, cfg.dither_freq_hz);
  // Figures describe the steady state: the model's learning phase is left out of both.
  f.learning_s = learning_end_s(r.turns);
  f.angle_samples = r.angles.size();
  f.allan_uncompensated = allan_of_angles(r.angles, cfg.k_fringes_per_rad, false, f.learning_s);
  f.allan_compensated = allan_of_angles(r.angles, cfg.k_fringes_per_rad, true, f.learning_s);
  if (g.model().samples() > 0) {
    f.lockin_rad_per_s = g.model().lockin_rad_per_s();
    f.beta_rad = g.model().beta_rad();
  }
  f.model_turnarounds_learned = g.model().samples();
  f.latitude_rad = latitude_rad;
  f.accuracy_rad = accuracy_rad;
  if (!r.angles.empty()) {
    const std::size_t stride = (r.angles.size() + CompensationFigures::kAngleSeriesPoints - 1) / CompensationFigures::kAngleSeriesPoints;
    const AngleSample& first = r.angles.front();
    const double to_deg = rad_to_deg(1.0 / (kTwoPi * cfg.k_fringes_per_rad));
    for (std::size_t i = 0; i < r.angles.size(); i += stride) {
      const AngleSample& a = r.angles[i];
      f.angle_series.push_back({a.time_s, (a.uncompensated_rad - first.uncompensated_rad) * to_deg,
                                (a.compensated_rad - first.compensated_rad) * to_deg});
    }
  }
  return f;
}

SimulatorFigures simulator_figures(std::span<const TurnaroundTruth> truth, const sim::GyroParams& p,
                                   double duration_s) {
  SimulatorFigures s;
  s.duration_s = duration_s;
  s.k_fringes_per_rad = p.k_fringes_per_rad();
  s.truth = summarize_truth(truth, s.k_fringes_per_rad, p.dither_freq_hz);
  s.rw_theory_rad_per_rt_s = dither_random_walk_rad_per_rt_s(p.lockin_rad_per_s(), p.shape, p.perimeter_m,
                                                             p.dither_amp_rad_per_s(), p.wavelength_m);
  return s;
}

}  // namespace rlgc::session::detail
