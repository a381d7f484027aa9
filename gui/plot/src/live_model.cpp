// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/gui/live_model.hpp"

#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc::gui {
namespace {
/// A compensator's turnaround matches the truth's within a quarter of a half dither period
/// (as core's match_to_truth).
double tolerance_s(double dither_freq_hz) { return 0.25 * 0.5 / dither_freq_hz; }
}  // namespace

LiveModel::LiveModel(double history_s, std::size_t pairs) : history_s_(history_s), max_pairs_(pairs) {}

void LiveModel::start(const session::SessionStart& start) {
  start_ = start;
  gyros_.assign(start.gyros.size(), GyroSeries{});
  for (std::size_t g = 0; g < start.gyros.size(); ++g) {
    gyros_[g].serial = start.gyros[g].serial;
    if (!start.gyros[g].compensators.empty()) {
      gyros_[g].k_fringes_per_rad = start.gyros[g].compensators[0].k_fringes_per_rad;
      gyros_[g].dither_freq_hz = start.gyros[g].compensators[0].dither_freq_hz;
    }
  }
}

void LiveModel::add(std::span<const TurnaroundRecord> turns, std::span<const AngleSample> angles) {
  for (const AngleSample& a : angles) {
    if (a.gyro >= gyros_.size()) continue;
    GyroSeries& g = gyros_[a.gyro];
    if (!g.first) g.first = a;
    const double to_deg = rad_to_deg(1.0 / (kTwoPi * g.k_fringes_per_rad));
    const bool gap = a.after_reset && g.angle_count > 0;
    g.angle_uncompensated_deg.append(a.time_s, (a.uncompensated_rad - g.first->uncompensated_rad) * to_deg, gap);
    g.angle_compensated_deg.append(a.time_s, (a.compensated_rad - g.first->compensated_rad) * to_deg, gap);
    g.fresh_angles.push_back(a);
    ++g.angle_count;
    last_t_ = std::max(last_t_, a.time_s);
  }
  for (const TurnaroundRecord& t : turns) {
    if (t.gyro >= gyros_.size()) continue;
    GyroSeries& g = gyros_[t.gyro];
    g.step_applied_rad.append(t.time_s, t.applied_step_rad);
    if (t.learning) g.learning_end_s = std::max(g.learning_end_s, t.time_s);
    if (g.has_truth) g.pending_records.push_back(t);
    last_t_ = std::max(last_t_, t.time_s);
  }
  for (GyroSeries& g : gyros_) match(g, false);
  trim();
}

void LiveModel::add_truth(std::span<const TurnaroundTruth> truth) {
  for (const TurnaroundTruth& t : truth) {
    if (t.gyro >= gyros_.size()) continue;
    GyroSeries& g = gyros_[t.gyro];
    g.has_truth = true;
    g.pending_truth.push_back(t);
  }
  for (GyroSeries& g : gyros_) match(g, false);
}

void LiveModel::match(GyroSeries& g, bool flush) {
  if (!g.has_truth || g.dither_freq_hz <= 0.0) return;
  const double tol = tolerance_s(g.dither_freq_hz);
  const double to_arcsec = kArcsecPerRad / (kTwoPi * g.k_fringes_per_rad);
  while (!g.pending_truth.empty()) {
    const TurnaroundTruth& t = g.pending_truth.front();
    // Records too early for this truth (and so for every later one) are no match.
    while (!g.pending_records.empty() && g.pending_records.front().time_s < t.time_s - tol) g.pending_records.pop_front();
    const bool have = !g.pending_records.empty() && std::abs(g.pending_records.front().time_s - t.time_s) <= tol;
    // Undecided until a record beyond the tolerance shows that none will come.
    const bool decided = have || flush || (!g.pending_records.empty() && g.pending_records.front().time_s > t.time_s + tol);
    if (!decided) break;
    const double applied = have ? g.pending_records.front().applied_step_rad : 0.0;
    g.error_unc_rad += t.true_step_rad;
    g.error_comp_rad += t.true_step_rad - applied;
    g.error_uncompensated_arcsec.append(t.time_s, g.error_unc_rad * to_arcsec);
    g.error_compensated_arcsec.append(t.time_s, g.error_comp_rad * to_arcsec);
    if (have) {
      if (!g.pending_records.front().learning) g.step_pairs.emplace_back(t.true_step_rad, applied);
      g.pending_records.pop_front();
      while (g.step_pairs.size() > max_pairs_) g.step_pairs.pop_front();
    }
    g.pending_truth.pop_front();
  }
}

void LiveModel::add_snapshot(const session::SessionSnapshot& s) {
  snapshot_ = s;
  for (std::size_t g = 0; g < s.gyros.size() && g < gyros_.size(); ++g) {
    if (s.gyros[g].lockin_deg_per_s) gyros_[g].lockin_deg_per_s.append(s.card_s, *s.gyros[g].lockin_deg_per_s);
    if (s.gyros[g].beta_rad) gyros_[g].beta_rad.append(s.card_s, *s.gyros[g].beta_rad);
  }
}

double LiveModel::first_t() const {
  double t = last_t_;
  for (const GyroSeries& g : gyros_) {
    if (!g.angle_compensated_deg.empty()) t = std::min(t, g.angle_compensated_deg.first_t());
  }
  return t;
}

std::size_t LiveModel::bytes() const {
  std::size_t n = 0;
  for (const GyroSeries& g : gyros_) {
    for (const SeriesPyramid* p : {&g.angle_uncompensated_deg, &g.angle_compensated_deg, &g.error_uncompensated_arcsec,
                                   &g.error_compensated_arcsec, &g.step_applied_rad, &g.lockin_deg_per_s, &g.beta_rad}) {
      n += p->bytes();
    }
    n += g.fresh_angles.capacity() * sizeof(AngleSample) + g.step_pairs.size() * sizeof(std::pair<double, double>);
  }
  return n;
}

void LiveModel::trim() {
  if (!(history_s_ > 0.0)) return;
  const double from = last_t_ - history_s_;
  for (GyroSeries& g : gyros_) {
    for (SeriesPyramid* p : {&g.angle_uncompensated_deg, &g.angle_compensated_deg, &g.error_uncompensated_arcsec,
                             &g.error_compensated_arcsec, &g.step_applied_rad, &g.lockin_deg_per_s, &g.beta_rad}) {
      p->trim_before(from);
    }
  }
}

}  // namespace rlgc::gui
