// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/session_summary.hpp"

#include <cmath>
#include <memory>

#include "rlgc/core/analysis/running_figures.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {

std::vector<const TurnaroundRecord*> match_to_truth(std::span<const TurnaroundRecord> turns,
                                                    std::span<const TurnaroundTruth> truth,
                                                    double dither_freq_hz) {
  const double tolerance_s = 0.25 * 0.5 / dither_freq_hz;
  std::vector<const TurnaroundRecord*> found(truth.size(), nullptr);
  std::size_t j = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double t = truth[i].time_s;
    while (j < turns.size() && turns[j].time_s < t - tolerance_s) ++j;
    if (j < turns.size() && std::abs(turns[j].time_s - t) <= tolerance_s) found[i] = &turns[j++];
  }
  return found;
}

TruthComparison compare_with_truth(std::span<const TurnaroundRecord> turns,
                                   std::span<const TurnaroundTruth> truth,
                                   double k_fringes_per_rad, double dither_freq_hz) {
  // The truth first, then every record: the learning phase's end is then known before any
  // truth is taken, and no record is let go before the truth that could match it came.
  TruthMatcher m(k_fringes_per_rad, dither_freq_hz);
  m.add_truth(truth);
  m.add_turns(turns);
  m.finish();
  return m.result();
}

double learning_end_s(std::span<const TurnaroundRecord> turns) {
  double end = 0.0;
  for (const TurnaroundRecord& t : turns) {
    if (t.learning) end = t.time_s;
  }
  return end;
}

AllanResult allan_of_angles(std::span<const AngleSample> samples, double k_fringes_per_rad,
                            bool compensated, double start_s) {
  AngleAllan a(k_fringes_per_rad, compensated, std::make_unique<MemoryPhaseStore>());
  a.set_start(start_s);
  for (const AngleSample& s : samples) a.add(s);
  return a.result();
}

AllanResult allan_of_angles_at(std::span<const AngleSample> samples, double k_fringes_per_rad, bool compensated,
                               double start_s, std::span<const double> taus_s) {
  MemoryPhaseStore x;
  AnglePhase phase(k_fringes_per_rad, compensated, x);
  phase.set_start(start_s);
  for (const AngleSample& s : samples) phase.add(s);
  AllanResult r;
  if (phase.intervals() < AnglePhase::kMinIntervals) return r;
  r.tau0_s = phase.tau0_s();
  r.samples = phase.intervals();
  r.curve = curve_of_rate_sums(allan_deviation(x.data(), 1.0, factors_for_taus(taus_s, r.tau0_s, x.size())), r.tau0_s);
  r.noise = fit_noise_terms(r.curve);
  return r;
}

}  // namespace rlgc
