// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/sweep.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/compensator/step_corrector.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::calib {
namespace {

/// The averaging times scored: the τ^-½ stretch of an RLG's Allan curve.
constexpr std::array kScoreTaus_s{0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};
/// Memory used for a forgetting factor of 1 (no forgetting) when a weight is needed.
constexpr double kNoForgettingMemory = 1e6;

double mean_curvature(const WindowFits& fits, const GyroCapture& c, TimeRange range) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.turns.size(); ++i) {
    if (!range.contains(c.turns[i].t_ref_s) || !fits.fits[i].ok) continue;
    sum += fits.fits[i].curvature_rad_per_s2;
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

/// Ω_L and β, their covariance, the count.
struct ThetaFit {
  bool ok = false;
  std::array<double, 2> theta{};
  std::array<double, 3> cov{};  // 00, 01, 11
  std::size_t n = 0;
};

/// Ω_L and β from the dither-free angle itself: each interval between consecutive pick-off
/// samples holds exactly one turnaround, so its phase increment is the input rate's share
/// plus that turnaround's whole step, y = θ·x + c·(±1) + 2πK·Ω_in·Δt + noise, with x the
/// first-order regressors (methods.md §2) from the fitted vertex phase and curvature and ±1
/// the beat pull that alternates with the direction of motion. Least squares gives θ
/// unbiased by the fit window (a fitted step misses the lock-in tail inside its window: up to
/// several %, depending on skip and fit).
///
/// A β that drifts at `beta_rate_rad_per_s` turns θ with it: θ(t) = R(β'·(t − t_ref))·θ(t_ref),
/// so θ·x = θ(t_ref)·(R(β'·(t − t_ref))ᵀ·x), and rotating each row's regressors back fits
/// θ(t_ref) (a constant θ over a drifting β fits the mean of a turning vector: shorter by
/// |sinc| of half the angle it turns through, a third of Ω_L for 4.5 rad).
ThetaFit fit_theta(const GyroCapture& c, const WindowFits& fits, TimeRange range, double beta_rate_rad_per_s = 0.0,
                   double t_ref_s = 0.0) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d aty = Eigen::Vector4d::Zero();
  double yy = 0.0;
  ThetaFit f;
  std::size_t t = 0;
  for (std::size_t i = 1; i < c.angles.size(); ++i) {
    const AngleSample& a0 = c.angles[i - 1];
    const AngleSample& a1 = c.angles[i];
    if (!range.contains(a0.time_s) || !range.contains(a1.time_s) || a1.after_reset || a1.segment != a0.segment) continue;
    while (t < c.turns.size() && c.turns[t].t_ref_s < a0.time_s) ++t;
    if (t + 1 < c.turns.size() && c.turns[t + 1].t_ref_s < a1.time_s) continue;  // two in one interval
    if (t >= c.turns.size() || c.turns[t].t_ref_s >= a1.time_s || c.turns[t].segment != a1.segment) continue;
    const StepFit& s = fits.fits[t];
    if (!s.ok) continue;
    const auto x = LockinModel::first_order_regressors(s.vertex_phase_rad, s.curvature_rad_per_s2, s.phase_minimum);
    const double turned_rad = beta_rate_rad_per_s * (c.turns[t].t_ref_s - t_ref_s);
    const double cs = std::cos(turned_rad);
    const double sn = std::sin(turned_rad);
    const Eigen::Vector4d row(cs * x[0] + sn * x[1], cs * x[1] - sn * x[0], s.phase_minimum ? 1.0 : -1.0,
                              a1.time_s - a0.time_s);
    const double y = a1.uncompensated_rad - a0.uncompensated_rad;
    ata += row * row.transpose();
    aty += row * y;
    yy += y * y;
    ++f.n;
  }
  if (f.n < 8) return f;
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(ata);
  if (ldlt.info() != Eigen::Success) return f;
  const Eigen::Vector4d p = ldlt.solve(aty);
  if (!p.allFinite()) return f;
  const double rss = std::max(yy - p.dot(aty), 0.0);
  const double s2 = rss / static_cast<double>(f.n - 4);
  const Eigen::Matrix4d cov = s2 * ldlt.solve(Eigen::Matrix4d::Identity());
  f.theta = {p(0), p(1)};
  f.cov = {cov(0, 0), cov(0, 1), cov(1, 1)};
  f.ok = true;
  return f;
}

double beta_of(const std::array<double, 2>& theta) { return std::atan2(-theta[1], -theta[0]); }

/// Least-squares slope of y on t and its standard error.
std::pair<double, double> slope(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = t.size();
  if (n < 3) return {0.0, 0.0};
  double mt = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mt += t[i];
    my += y[i];
  }
  mt /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double stt = 0.0, sty = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    stt += (t[i] - mt) * (t[i] - mt);
    sty += (t[i] - mt) * (y[i] - my);
  }
  if (!(stt > 0.0)) return {0.0, 0.0};
  const double b = sty / stt;
  double rss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = y[i] - my - b * (t[i] - mt);
    rss += r * r;
  }
  return {b, std::sqrt(rss / static_cast<double>(n - 2) / stt)};
}

/// Why an ARW fit gave no figure, in the user's terms.
std::string why_no_arw(const ArwFit& f, std::size_t angle_samples) {
  constexpr std::size_t kFewestSamples = 8;
  if (angle_samples < kFewestSamples) return "fewer than 8 dither-free angle samples (no pick-off?)";
  if (f.below_resolution) {
    return fmt::format("no τ^-½ part above the white angle noise over 0.1–10 s: the ARW is below {:.3g} deg/√h "
                       "(95 % upper bound), more data resolves it",
                       rad_per_rt_s_to_deg_per_rt_h(f.upper));
  }
  return "too little data for the Allan deviation over 0.1–10 s";
}

}  // namespace

std::string Candidate::label() const {
  switch (kind) {
    case EstimatorKind::model: return fmt::format("model skip {} fit {} forgetting {}", skip, fit, forgetting);
    case EstimatorKind::joint: return fmt::format("joint skip {} fit {}", skip, fit);
    case EstimatorKind::paper: return fmt::format("paper {} points", paper_points);
    case EstimatorKind::none: return "none";
  }
  return "?";
}

EstimatorSettings Candidate::settings() const {
  EstimatorSettings s;
  s.kind = kind;
  s.skip = skip;
  s.fit = fit;
  s.forgetting = forgetting;
  s.model_warmup = warmup;
  s.paper_points = paper_points;
  s.paper_zero_crossings_only = paper_zero_crossings_only;
  s.harmonics = harmonics;
  s.adaptive_memory = adaptive_memory;
  s.consistency_check = consistency_check;
  return s;
}

double Candidate::memory_turnarounds() const {
  if (kind != EstimatorKind::model) return 0.0;
  return forgetting < 1.0 ? 1.0 / (1.0 - forgetting) : kNoForgettingMemory;
}

WindowFits fit_window(const GyroCapture& c, const Candidate& candidate) {
  WindowFits w;
  fit_window(c, candidate, w);
  return w;
}

void fit_window(const GyroCapture& c, const Candidate& candidate, WindowFits& w) {
  start_fits(c, candidate, w);
  WindowFits* const out = &w;
  fit_windows(c, std::span<const Candidate>(&candidate, 1), std::span<WindowFits* const>(&out, 1), 0, c.turns.size());
}

void start_fits(const GyroCapture& c, const Candidate& candidate, WindowFits& w) {
  w.fit_kind = candidate.kind == EstimatorKind::paper ? EstimatorKind::paper : EstimatorKind::joint;
  w.skip = candidate.skip;
  w.fit = candidate.fit;
  w.fits.assign(c.turns.size(), StepFit{});
}

void fit_windows(const GyroCapture& c, std::span<const Candidate> windows, std::span<WindowFits* const> out,
                 std::size_t begin, std::size_t end) {
  // The joint windows by skip: the fits of one skip share their first pass.
  struct SkipGroup {
    int skip = 0;
    int fit_lo = kMaxJointFitCrossings;
    int fit_hi = 0;
    std::vector<std::size_t> windows;
  };
  std::vector<SkipGroup> groups;
  for (std::size_t k = 0; k < windows.size(); ++k) {
    const Candidate& cand = windows[k];
    if (cand.kind == EstimatorKind::paper) continue;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const SkipGroup& x) { return x.skip == cand.skip; });
    if (g == groups.end()) g = groups.insert(groups.end(), SkipGroup{cand.skip, cand.fit, cand.fit, {}});
    g->fit_lo = std::min(g->fit_lo, cand.fit);
    g->fit_hi = std::max(g->fit_hi, cand.fit);
    g->windows.push_back(k);
  }
  // The crossings every group needs, prepared once per turnaround.
  int nearest = kMaxJointFitCrossings;
  int farthest = 0;
  for (const SkipGroup& g : groups) {
    nearest = std::min(nearest, g.skip);
    farthest = std::max(farthest, g.skip + g.fit_hi);
  }
  // Per thread: 34 kB of terms, reused for every turnaround.
  thread_local JointFitTerms terms;
  std::array<StepFit, kMaxJointFitCrossings> by_fit;
  std::vector<Crossing> buffer;
  end = std::min(end, c.turns.size());
  for (std::size_t i = begin; i < end; ++i) {
    const TurnaroundWindow tw = c.window(i, buffer);
    if (!groups.empty()) terms.prepare(tw, nearest, farthest);
    for (const SkipGroup& g : groups) {
      terms.solve_fits(g.skip, g.fit_lo, g.fit_hi, by_fit);
      for (const std::size_t k : g.windows) out[k]->fits[i] = by_fit[static_cast<std::size_t>(windows[k].fit - g.fit_lo)];
    }
    for (std::size_t k = 0; k < windows.size(); ++k) {
      const Candidate& cand = windows[k];
      if (cand.kind == EstimatorKind::paper) {
        out[k]->fits[i] = fit_paper(tw, cand.paper_points, cand.paper_zero_crossings_only);
      }
    }
  }
}

Score evaluate(const GyroCapture& c, const WindowFits& fits, const Candidate& cand, TimeRange range,
               const std::optional<LockinPrior>& warm, double scored_from_s) {
  Score s;
  // The compensator's own decision per turnaround (a warm start only for the model).
  StepCorrector corrector(c.k_fringes_per_rad, cand.settings(),
                          cand.kind == EstimatorKind::model ? warm : std::optional<LockinPrior>{});
  // What GyroCompensator::estimate does with each fit, and the running sum of applied
  // steps within each continuity segment. The buffers are reused across calls: a sweep
  // evaluates hundreds of settings, and fresh buffers of this size cost page faults.
  thread_local std::vector<TurnaroundRecord> records;
  thread_local std::vector<double> sums;
  thread_local std::vector<std::uint64_t> record_segment;
  thread_local std::vector<AngleSample> angles;
  thread_local std::vector<Crossing> window_buffer;
  StepFit second_fit;
  records.clear();
  sums.clear();
  record_segment.clear();
  angles.clear();
  std::uint64_t segment = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < c.turns.size(); ++i) {
    const CachedTurnaround& t = c.turns[i];
    if (!range.contains(t.t_ref_s)) continue;
    if (records.empty() || t.segment != segment) sum = 0.0;
    segment = t.segment;
    // The fit the compensator would have made here, as its model stands: once the model
    // carries harmonics it also fits the second one's ripple, refitted here on demand (only
    // a gyro with harmonics gets there, so the shared fits stay those without).
    const StepFit* fp = &fits.fits[i];
    if (fits.fit_kind == EstimatorKind::joint && corrector.fit_second_harmonic()) {
      second_fit = fit_joint(c.window(i, window_buffer), cand.skip, cand.fit, true);
      fp = &second_fit;
    }
    const StepFit& f = *fp;
    TurnaroundRecord rec;
    rec.time_s = t.t_ref_s;
    rec.reversals = t.reversals;
    if (f.ok) {
      rec.phase_minimum = f.phase_minimum;
      rec.vertex_phase_rad = f.vertex_phase_rad;
      rec.curvature_rad_per_s2 = f.curvature_rad_per_s2;
      rec.fit_step_rad = f.step_rad;
      rec.estimated = cand.kind != EstimatorKind::none;
      rec.set_correction(corrector.correct(f, t.reversals));
    } else {
      ++s.failed_fits;
    }
    sum += rec.applied_step_rad;
    sums.push_back(sum);
    record_segment.push_back(t.segment);
    records.push_back(rec);
  }
  s.turnarounds = records.size();
  // The compensated angle at each pick-off: ψ less the steps applied before it.
  std::size_t next = 0;
  for (const AngleSample& a : c.angles) {
    if (!range.contains(a.time_s) || a.time_s < scored_from_s) continue;
    while (next < records.size() && records[next].time_s < a.time_s) ++next;
    AngleSample out = a;
    const double applied = next > 0 && record_segment[next - 1] == a.segment ? sums[next - 1] : 0.0;
    out.compensated_rad = a.uncompensated_rad - applied;
    angles.push_back(out);
  }
  s.angle_samples = angles.size();
  s.learning_s = learning_end_s(records);
  const double start = std::max({range.from_s, s.learning_s, scored_from_s});
  s.data_s = std::max(range.to_s - start, 0.0);
  const AllanResult allan = allan_of_angles_at(angles, c.k_fringes_per_rad, true, start, kScoreTaus_s);
  s.arw = fit_arw(allan.curve, kArwTauMin_s, kArwTauMax_s);
  if (!s.arw.ok) s.why_not = why_no_arw(s.arw, angles.size());
  s.ok = s.arw.ok;
  if (corrector.model().samples() > 0) {
    const double lockin = corrector.model().lockin_rad_per_s();
    s.learned = LockinPrior{lockin, corrector.model().beta_rad(), std::max(cand.memory_turnarounds(), 1.0),
                            mean_curvature(fits, c, range)};
  }
  if (!c.truth.empty()) {
    // The simulator's turnarounds come in time order: the range is one stretch of them (a
    // copy would be tens of MB per call, and fresh pages fault on every thread).
    const auto by_time = [](const TurnaroundTruth& t, double time_s) { return t.time_s < time_s; };
    const double truth_from_s = std::max(range.from_s, scored_from_s);
    const auto from = std::lower_bound(c.truth.begin(), c.truth.end(), truth_from_s, by_time);
    const auto to = std::lower_bound(from, c.truth.end(), range.to_s, by_time);
    const std::span<const TurnaroundTruth> truth(from, to);
    const auto scored = std::lower_bound(records.begin(), records.end(), truth_from_s,
                                         [](const TurnaroundRecord& r, double time_s) { return r.time_s < time_s; });
    const auto scored_records =
        std::span<const TurnaroundRecord>(records).subspan(static_cast<std::size_t>(scored - records.begin()));
    if (!truth.empty()) s.truth = compare_with_truth(scored_records, truth, c.k_fringes_per_rad, c.dither_freq_hz);
  }
  return s;
}

Score evaluate_uncompensated(const GyroCapture& c, TimeRange range) {
  Score s;
  std::vector<AngleSample> angles;
  for (const AngleSample& a : c.angles) {
    if (range.contains(a.time_s)) angles.push_back(a);
  }
  s.angle_samples = angles.size();
  s.data_s = range.length_s();
  for (const CachedTurnaround& t : c.turns) s.turnarounds += range.contains(t.t_ref_s) ? 1U : 0U;
  const AllanResult allan = allan_of_angles_at(angles, c.k_fringes_per_rad, false, range.from_s, kScoreTaus_s);
  s.arw = fit_arw(allan.curve, kArwTauMin_s, kArwTauMax_s);
  s.ok = s.arw.ok;
  if (!s.ok) s.why_not = why_no_arw(s.arw, angles.size());
  return s;
}

Score combine(std::span<const Score> scores) {
  if (scores.size() == 1) return scores[0];
  Score s;
  double weight = 0.0;
  double n2 = 0.0;
  for (const Score& r : scores) {
    s.turnarounds += r.turnarounds;
    s.failed_fits += r.failed_fits;
    s.angle_samples += r.angle_samples;
    s.data_s += r.data_s;
    if (!r.ok) continue;
    n2 += r.arw.edf * r.arw.arw * r.arw.arw;
    weight += r.arw.edf;
  }
  // The truth (simulated recordings): random walks combined as variances, by turnarounds.
  TruthComparison truth;
  double unc2 = 0.0, comp2 = 0.0, turns = 0.0;
  bool all_truth = true;
  for (const Score& r : scores) {
    if (!r.truth) {
      all_truth = false;
      continue;
    }
    const double n = static_cast<double>(r.truth->matched);
    unc2 += n * r.truth->rw_uncompensated_rad_per_rt_s * r.truth->rw_uncompensated_rad_per_rt_s;
    comp2 += n * r.truth->rw_compensated_rad_per_rt_s * r.truth->rw_compensated_rad_per_rt_s;
    turns += n;
    truth.truth_turnarounds += r.truth->truth_turnarounds;
    truth.matched += r.truth->matched;
    truth.learning += r.truth->learning;
  }
  if (all_truth && turns > 0.0) {
    truth.rw_uncompensated_rad_per_rt_s = std::sqrt(unc2 / turns);
    truth.rw_compensated_rad_per_rt_s = std::sqrt(comp2 / turns);
    s.truth = truth;
  }
  if (!(weight > 0.0)) {
    s.why_not = "no recording could be scored";
    return s;
  }
  s.arw.ok = true;
  s.arw.arw = std::sqrt(n2 / weight);
  s.arw.edf = weight;
  s.arw.standard_error = s.arw.arw / std::sqrt(2.0 * weight);
  s.arw.lo = s.arw.arw * std::sqrt(weight / chi_square_quantile(0.975, weight));
  s.arw.hi = s.arw.arw * std::sqrt(weight / chi_square_quantile(0.025, weight));
  s.ok = true;
  return s;
}

std::size_t select_one_standard_error(std::span<const Candidate> candidates, std::span<const Score> scores,
                                      const Candidate& preferred) {
  const std::size_t none = candidates.size();
  // A score counts where its ARW is resolved: an estimate whose interval spans orders of
  // magnitude (the edges' white noise over a small walk: 5e-5 deg/√h, "95 %" 2.8e23–2.8e23)
  // ranks nothing. Only where no score is resolved, and none is bounded (below), every
  // fitted one counts, as before.
  auto resolved = [&](std::size_t i) {
    return scores[i].ok && arw_resolved(scores[i].arw.arw, scores[i].arw.lo, scores[i].arw.hi);
  };
  auto best_of = [&](auto counts) {
    std::size_t best = none;
    for (std::size_t i = 0; i < scores.size(); ++i) {
      if (counts(i) && (best == none || scores[i].arw.arw < scores[best].arw.arw)) best = i;
    }
    return best;
  };
  std::size_t best = best_of(resolved);
  // A setting whose walk the record cannot resolve, but bounds (95 %) below the best resolved
  // one's ARW, is better than every resolved setting. (On the independent simulator's
  // resonator dither, 120 s, the edges' white noise hid the model's walk below 7.9e-4
  // deg/√h, and the rule took the joint fit's resolved 1.7e-3: a profile 10× worse than the
  // default.) Nothing ranks such settings among themselves: the preferred one if it is
  // there, else the one with the lowest bound.
  const double resolved_best = best != none ? scores[best].arw.arw : std::numeric_limits<double>::infinity();
  std::size_t bounded = none;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    const ArwFit& a = scores[i].arw;
    if (scores[i].ok || !a.below_resolution || !(a.upper > 0.0) || !(a.upper < resolved_best)) continue;
    if (bounded == none || candidates[i] == preferred ||
        (!(candidates[bounded] == preferred) && a.upper < scores[bounded].arw.upper)) {
      bounded = i;
    }
  }
  if (bounded != none) return bounded;
  auto counts = [&](std::size_t i) { return best != none ? resolved(i) : scores[i].ok; };
  if (best == none) best = best_of(counts);
  if (best == none) return none;
  const double threshold = scores[best].arw.arw + scores[best].arw.standard_error;
  auto simplicity = [&](std::size_t i) {
    const Candidate& c = candidates[i];
    return std::make_tuple(c.skip + c.fit, c.kind == EstimatorKind::model ? 1 : 0, c.fit, c.skip,
                           std::abs(c.forgetting - preferred.forgetting), i);
  };
  std::size_t chosen = best;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (counts(i) && scores[i].arw.arw <= threshold && simplicity(i) < simplicity(chosen)) chosen = i;
  }
  return chosen;
}

namespace {
/// Ω_L and β of a θ fit, with their standard errors, into `e`.
void take_theta(const ThetaFit& f, double k, LockinEstimate& e) {
  const double r = std::hypot(f.theta[0], f.theta[1]);
  e.lockin_rad_per_s = r / (kTwoPi * k);
  e.beta_rad = beta_of(f.theta);
  const std::array<double, 2> g{f.theta[0] / r, f.theta[1] / r};
  const std::array<double, 2> h{-f.theta[1] / (r * r), f.theta[0] / (r * r)};
  auto quad = [&](const std::array<double, 2>& v) {
    return v[0] * v[0] * f.cov[0] + 2.0 * v[0] * v[1] * f.cov[1] + v[1] * v[1] * f.cov[2];
  };
  e.lockin_sigma_rad_per_s = std::sqrt(std::max(quad(g), 0.0)) / (kTwoPi * k);
  e.beta_sigma_rad = std::sqrt(std::max(quad(h), 0.0));
}
}  // namespace

LockinEstimate identify_lockin(const GyroCapture& c, const WindowFits& fits, TimeRange range, std::size_t blocks) {
  LockinEstimate e;
  const ThetaFit all = fit_theta(c, fits, range);
  e.turnarounds = all.n;
  if (!all.ok) {
    e.why_not = "too few fitted turnarounds to identify Ω_L and β";
    return e;
  }
  const double k = c.k_fringes_per_rad;
  take_theta(all, k, e);
  e.ok = true;
  // Drift: the same over consecutive stretches, and a straight line through them.
  std::vector<double> t_h;
  std::vector<double> lockin;
  std::vector<double> lockin_sigma;
  std::vector<double> beta;
  const double step = range.length_s() / static_cast<double>(std::max<std::size_t>(blocks, 1));
  for (std::size_t b = 0; b < blocks; ++b) {
    const TimeRange part{range.from_s + step * static_cast<double>(b), range.from_s + step * static_cast<double>(b + 1)};
    const ThetaFit f = fit_theta(c, fits, part);
    if (!f.ok) continue;
    LockinEstimate of_block;
    take_theta(f, k, of_block);
    LockinBlock blk{0.5 * (part.from_s + part.to_s), of_block.lockin_rad_per_s, of_block.beta_rad};
    // β unwrapped along the blocks (a drift can turn it through several π), the first
    // block near the whole range's value.
    const double previous = e.blocks.empty() ? e.beta_rad : e.blocks.back().beta_rad;
    blk.beta_rad = previous + std::remainder(blk.beta_rad - previous, kTwoPi);
    e.blocks.push_back(blk);
    t_h.push_back(blk.t_mid_s / kSecondsPerHour);
    lockin.push_back(blk.lockin_rad_per_s);
    lockin_sigma.push_back(of_block.lockin_sigma_rad_per_s);
    beta.push_back(blk.beta_rad);
  }
  std::tie(e.beta_drift_rad_per_h, e.beta_drift_sigma_rad_per_h) = slope(t_h, beta);
  if (e.beta_drifts()) {
    // β turns: Ω_L from the whole range with the regressors turned along, β as it stood at
    // the range's end (where a following session starts nearest), its error with the
    // slope's carried from the blocks' mean time.
    const double rate_rad_per_s = e.beta_drift_rad_per_h / kSecondsPerHour;
    const ThetaFit turned = fit_theta(c, fits, range, rate_rad_per_s, range.to_s);
    if (turned.ok) {
      take_theta(turned, k, e);
      double mean_t_h = 0.0;
      for (const double t : t_h) mean_t_h += t / static_cast<double>(t_h.size());
      const double lever_h = range.to_s / kSecondsPerHour - mean_t_h;
      e.beta_sigma_rad = std::hypot(e.beta_sigma_rad, e.beta_drift_sigma_rad_per_h * lever_h);
      e.beta_at_s = range.to_s;
      e.beta_turned = true;
    }
  }
  // Blocks that scatter beyond their own noise (a drifting Ω_L): σ of the mean scaled by the
  // Birge ratio, so that it holds the excess scatter and not the regression's noise alone.
  if (lockin.size() >= 3) {
    double chi2 = 0.0;
    std::size_t used = 0;
    for (std::size_t i = 0; i < lockin.size(); ++i) {
      if (!(lockin_sigma[i] > 0.0)) continue;
      const double z = (lockin[i] - e.lockin_rad_per_s) / lockin_sigma[i];
      chi2 += z * z;
      ++used;
    }
    const double birge = used >= 3 ? std::sqrt(chi2 / static_cast<double>(used - 1)) : 0.0;
    if (birge > 1.0) e.lockin_sigma_rad_per_s *= birge;
  }
  std::vector<double> rel(lockin.size());
  for (std::size_t i = 0; i < lockin.size(); ++i) rel[i] = lockin[i] / e.lockin_rad_per_s;
  std::tie(e.lockin_drift_per_h, e.lockin_drift_sigma_per_h) = slope(t_h, rel);
  return e;
}

DitherEstimate measure_dither(const GyroCapture& c, const WindowFits& fits, TimeRange range) {
  DitherEstimate d;
  // Half periods: consecutive turnarounds of one continuity segment.
  double span = 0.0;
  std::size_t intervals = 0;
  const CachedTurnaround* previous = nullptr;
  for (const CachedTurnaround& t : c.turns) {
    if (!range.contains(t.t_ref_s)) continue;
    if (previous != nullptr && previous->segment == t.segment) {
      span += t.t_ref_s - previous->t_ref_s;
      ++intervals;
    }
    previous = &t;
  }
  if (intervals < 10 || !(span > 0.0)) return d;
  d.freq_hz = static_cast<double>(intervals) / (2.0 * span);
  // Its uncertainty from the scatter of the half periods about their mean.
  double ss = 0.0;
  previous = nullptr;
  const double half = span / static_cast<double>(intervals);
  for (const CachedTurnaround& t : c.turns) {
    if (!range.contains(t.t_ref_s)) continue;
    if (previous != nullptr && previous->segment == t.segment) {
      const double dt = t.t_ref_s - previous->t_ref_s - half;
      ss += dt * dt;
    }
    previous = &t;
  }
  const double half_sigma = std::sqrt(ss / static_cast<double>(intervals - 1) / static_cast<double>(intervals));
  d.freq_sigma_hz = d.freq_hz * half_sigma / half;
  // Peak rate from the curvature: a = 2πK·Ω_d·2πf_d.
  std::vector<double> rates;
  for (std::size_t i = 0; i < c.turns.size(); ++i) {
    if (!range.contains(c.turns[i].t_ref_s) || !fits.fits[i].ok) continue;
    rates.push_back(fits.fits[i].curvature_rad_per_s2 / (kTwoPi * c.k_fringes_per_rad * kTwoPi * d.freq_hz));
  }
  d.turnarounds = rates.size();
  if (rates.size() < 10) return d;
  double mean = 0.0;
  for (const double r : rates) mean += r;
  mean /= static_cast<double>(rates.size());
  double var = 0.0;
  for (const double r : rates) var += (r - mean) * (r - mean);
  var /= static_cast<double>(rates.size() - 1);
  d.peak_rate_rad_per_s = mean;
  d.peak_rate_sigma_rad_per_s = std::sqrt(var / static_cast<double>(rates.size()));
  d.peak_rate_spread_rel = std::sqrt(var) / mean;
  d.ok = true;
  return d;
}

double minimum_data_s(double angle_rate_hz, double relative_error) {
  if (!(angle_rate_hz > 0.0)) return 0.0;
  // Overlapping ADEV of white FM at τ = 1 s (m samples): edf ≈ (3(N−1)/(2m) − 2(N−2)/N)·4m²/(4m²+5);
  // its relative standard error is 1/√(2·edf).
  const double m = angle_rate_hz;
  const double edf = 1.0 / (2.0 * relative_error * relative_error);
  const double n = (edf * (4.0 * m * m + 5.0) / (4.0 * m * m) + 2.0) * 2.0 * m / 3.0 + 1.0;
  const double for_ranking = n / angle_rate_hz;
  const double for_longest_tau = (2.0 * kArwTauMax_s * angle_rate_hz + 1.0) / angle_rate_hz;
  return std::max(for_ranking, for_longest_tau);
}

}  // namespace rlgc::calib
