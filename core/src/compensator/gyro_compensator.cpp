// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/gyro_compensator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rlgc/core/units.hpp"

namespace rlgc {
std::string_view to_string(AngleSource source) {
  switch (source) {
    case AngleSource::automatic: return "auto";
    case AngleSource::pickoff: return "pickoff";
    case AngleSource::edges: return "edges";
  }
  return "?";
}

std::optional<AngleSource> parse_angle_source(std::string_view name) {
  for (const AngleSource s : {AngleSource::automatic, AngleSource::pickoff, AngleSource::edges}) {
    if (name == to_string(s)) return s;
  }
  return std::nullopt;
}

GyroCompensator::GyroCompensator(std::size_t gyro, const GyroCompensatorConfig& config)
    : gyro_(gyro),
      config_(config),
      decoder_(config.mode),
      corrector_(config.k_fringes_per_rad, config.estimator, config.lockin_prior),
      dither_(config.dither_freq_hz, config.k_fringes_per_rad),
      ring_(kRing),
      scratch_(2 * kMaxWindow),
      window_crossings_(std::max(config.estimator.window(), config.capture_crossings)),
      smoother_(config.pickoff_smoothing),
      pattern_(decoder_.phase_step_rad()) {
  if (config.angle_source == AngleSource::edges) stripper_.emplace(gyro);
}

void GyroCompensator::reset() {
  // The pick-offs whose crossings came before the break are good samples.
  resolve_pickoffs(true);
  ++counters_.resets;
  decoder_.resync();
  chatter_.reset();
  count_ = 0;
  cluster_open_ = false;
  region_start_ = 0;
  applied_sum_rad_ = 0.0;
  applied_.clear();
  pending_pickoffs_.clear();
  // Samples resolved before the break are good; their fits use only their own side of it.
  smoother_.flush(out_angles_);
  dither_.on_reset();
  if (stripper_) stripper_->on_reset(counters_.resets);
  reset_pending_ = true;
}

void GyroCompensator::on_gap() { reset(); }

void GyroCompensator::finish() {
  resolve_pickoffs(true);
  smoother_.flush(out_angles_);
}

void GyroCompensator::on_edge(double time_s, SignalRole role, Edge edge) {
  ++counters_.edges;
  if (role == SignalRole::pickoff) {
    // Only rising and falling zero crossings of the dither angle; both are dither-free. With
    // the angle from the edges they are where the level pattern is learned, for the fits.
    pending_pickoffs_.push_back(PendingPickoff{time_s, count_});
    return;
  }
  const DecodedEdge d = decoder_.feed(role, edge);
  switch (d.status) {
    case DecodeStatus::ok: break;
    case DecodeStatus::lost_edge: reset(); return;
    case DecodeStatus::syncing:
    case DecodeStatus::ignored: return;
  }
  if (chattering_) [[unlikely]] {
    filter(Crossing{time_s, d.level});
    return;
  }
  // Comparators that have never chattered bypass the filter (it costs ≈ 2 ns per crossing,
  // a fifth of the per-event path); on_crossing sets chattering_ at the first sign of it.
  accept(Crossing{time_s, d.level}, d.reversal);
}

void GyroCompensator::on_edges(const EdgeLane& lane) {
  std::size_t i = 0;
  while (i < lane.size()) {
    i = take_plain_crossings(lane, i);
    if (i == lane.size()) break;
    const EdgeCode code = lane.codes[i];
    on_edge(lane.time_s(i), role_of(code), edge_of(code));
    ++i;
  }
}

std::size_t GyroCompensator::take_plain_crossings(const EdgeLane& lane, std::size_t i) {
  // What on_edge() does beyond decoding and storing a crossing happens at a pick-off, a lost
  // edge, a reversal, the crossing that closes a turnaround, a pick-off that is due but waits
  // for a turnaround's window to close — and at every crossing of chattering comparators.
  // Those go to on_edge(); the rest, ≈ 99 % of a gyro's edges, run here, a stretch ending
  // where a pick-off has the crossings its fit needs after it. The edge angle's fit takes
  // every crossing of the stretch in turn (no turnaround falls inside one).
  std::size_t limit = lane.size() - i;
  if (!pending_pickoffs_.empty()) {
    const std::uint64_t due_at =
        pending_pickoffs_.front().crossings_before + static_cast<std::uint64_t>(LevelPattern::kSideCrossings);
    if (due_at <= count_) return i;
    limit = std::min<std::size_t>(limit, due_at - count_);
  }
  QuadratureDecoder::Run run;
  if (chattering_ || !decoder_.begin_run(run)) return i;
  if (cluster_open_) {
    // on_crossing closes an open cluster at the crossing of this index.
    const std::uint64_t window_size = std::max<std::uint64_t>(static_cast<std::uint64_t>(window()), 1);
    const std::uint64_t close_at = cluster_first_after_ + window_size - 1;
    limit = close_at > count_ ? std::min<std::size_t>(limit, close_at - count_) : 0;
  }
  const QuadratureDecoder::Run::Stretch s = run.scan(lane.codes.data() + i, limit);
  // Only the stretch's last crossings are stored: every reader of the ring looks back from
  // the end of a stretch (a stretch ends before each reversal, pick-off and closing crossing,
  // and where a waiting pick-off is due), a fit's window at most window() crossings and a
  // pick-off's fit LevelPattern::kSideCrossings on each side of it.
  const std::size_t kept =
      std::min({s.count, kRing, static_cast<std::size_t>(std::max({window(), 2, LevelPattern::kSideCrossings}))});
  Crossing* const ring = ring_.data();
  for (std::size_t k = s.count - kept; k < s.count; ++k) {
    ring[(count_ + k) % kRing] =
        Crossing{lane.time_s(i + k), s.first_level + static_cast<std::int64_t>(k) * s.direction};
  }
  if (stripper_) {
    stripper_->on_crossings(lane.ticks.subspan(i, s.count), lane.tick_s, s.first_level, s.direction,
                            decoder_.phase_step_rad());
  }
  counters_.edges += s.count;
  count_ += s.count;
  decoder_.end_run(run);
  if (!pending_pickoffs_.empty()) resolve_pickoffs();
  return i + s.count;
}

void GyroCompensator::filter(const Crossing& c) {
  const int released = chatter_.feed(c);
  // The second of a released pair is the turnaround's reversal.
  for (int i = 0; i < released; ++i) accept(chatter_.released(i), i == 1);
}

void GyroCompensator::accept(const Crossing& c, bool reversal) {
  on_crossing(c, reversal);
  if (stripper_) stripper_->on_crossing(c.time_s, static_cast<double>(c.level) * decoder_.phase_step_rad());
  // Tested here, not in resolve_pickoffs: a call per crossing that returns at once was 7 %
  // of the per-event path (perf of bench_compensator).
  if (!pending_pickoffs_.empty()) resolve_pickoffs();
}

void GyroCompensator::on_crossing(const Crossing& c, bool reversal) {
  const std::uint64_t index = count_++;
  ring_[index % kRing] = c;
  const auto window_size = static_cast<std::uint64_t>(window());
  if (reversal) {
    // Two reversals in a row are a run of three at one level, which no clean turnaround
    // makes: from the next crossing on, every crossing goes through the chatter filter (only
    // the run that revealed it passes unfolded). Checked here, once per reversal, not per edge.
    if (cluster_open_ && index == cluster_first_after_ + 1) chattering_ = true;
    if (!cluster_open_) {
      cluster_open_ = true;
      cluster_last_before_ = index - 1;
      cluster_reversals_ = 0;
    }
    ++cluster_reversals_;
    cluster_first_after_ = index;
    return;
  }
  // A cluster ends once a full window of crossings has followed its last reversal.
  if (cluster_open_ && index - cluster_first_after_ + 1 >= window_size) close_cluster();
}

void GyroCompensator::close_cluster() {
  cluster_open_ = false;
  if (cluster_reversals_ % 2 == 0) {
    // Chatter that went back and forth at a level without turning the phase around.
    counters_.chatter_passes += 1;
    return;
  }
  counters_.chatter_merged += cluster_reversals_ - 1;
  estimate(cluster_last_before_, cluster_first_after_, cluster_reversals_);
  region_start_ = cluster_first_after_;
}

void GyroCompensator::estimate(std::uint64_t last_before, std::uint64_t first_after,
                               std::uint32_t reversals) {
  const EstimatorSettings& es = config_.estimator;
  const auto want = std::min<std::uint64_t>(static_cast<std::uint64_t>(window()), kMaxWindow);
  // The before side may not reach back into the previous turnaround or out of the ring.
  const std::uint64_t oldest = count_ > kRing ? count_ - kRing : 0;
  const std::uint64_t floor_index = std::max(region_start_, oldest);
  const std::uint64_t n_before =
      last_before + 1 >= floor_index ? std::min(want, last_before + 1 - floor_index) : 0;
  const std::uint64_t n_after = std::min(want, count_ - first_after);

  const std::span<const Crossing> before = ring_span(last_before + 1 - n_before, n_before, scratch_.data());
  const std::span<const Crossing> after = ring_span(first_after, n_after, scratch_.data() + kMaxWindow);

  const Crossing& b0 = at(last_before);
  const Crossing& a0 = at(first_after);
  TurnaroundWindow w;
  w.t_ref_s = 0.5 * (b0.time_s + a0.time_s);
  w.phase_step_rad = decoder_.phase_step_rad();
  w.dither_omega_rad_per_s = kTwoPi * dither_.fit_freq_hz();
  w.phase_ref_rad = static_cast<double>(a0.level) * w.phase_step_rad;
  w.quadrature_error_rad = pattern_.quadrature_error_rad();
  w.before = before;
  w.after = after;

  if (sink_ != nullptr) sink_->on_window(gyro_, w, reversals, counters_.resets);
  TurnaroundRecord rec;
  rec.gyro = gyro_;
  rec.time_s = w.t_ref_s;
  rec.reversals = reversals;
  rec.known_at_s = at(count_ - 1).time_s;
  const StepFit fit = es.kind == EstimatorKind::paper
                          ? fit_paper(w, es.paper_points, es.paper_zero_crossings_only)
                          : fit_joint(w, es.skip, es.fit, corrector_.fit_second_harmonic());
  ++counters_.turnarounds;
  // Every turnaround's time counts, fitted or not: the frequency the next fit assumes then
  // depends only on where the turnarounds are, as in calibration's refits of a capture.
  dither_.on_turnaround(rec.time_s, fit.ok ? fit.curvature_rad_per_s2 : 0.0);
  if (fit.ok) {
    rec.phase_minimum = fit.phase_minimum;
    rec.vertex_phase_rad = fit.vertex_phase_rad;
    rec.curvature_rad_per_s2 = fit.curvature_rad_per_s2;
    rec.fit_step_rad = fit.step_rad;
    rec.fit_sigma_rad = std::sqrt(fit.step_var_rad2);
    rec.estimated = es.kind != EstimatorKind::none;
    rec.set_correction(corrector_.correct(fit, reversals));
    if (rec.estimated) ++counters_.estimated;
  }
  applied_sum_rad_ += rec.applied_step_rad;
  applied_.emplace_back(rec.time_s, applied_sum_rad_);
  // The edge angle waits for the measured dither frequency: its carrier must match the
  // dither to 1e-4 over a period, the nominal one may be off by percent.
  if (stripper_) stripper_->on_turnaround(rec.time_s, applied_sum_rad_, dither_.freq_hz().value_or(0.0));
  out_turns_.push_back(rec);
}

std::span<const Crossing> GyroCompensator::ring_span(std::uint64_t first, std::uint64_t n, Crossing* scratch) const {
  const std::size_t start = first % kRing;
  // Most windows lie in one piece of the ring and are read where they are; one that wraps
  // round its end is copied in order (a fit reads each crossing several times).
  if (start + n <= kRing) return {ring_.data() + start, n};
  for (std::uint64_t i = 0; i < n; ++i) scratch[i] = at(first + i);
  return {scratch, n};
}

void GyroCompensator::resolve_pickoffs(bool final) {
  if (count_ < 2 || (cluster_open_ && !final)) return;
  const Crossing& newest = at(count_ - 1);
  const std::uint64_t oldest = count_ > kRing ? count_ - kRing : 0;
  const auto side = static_cast<std::uint64_t>(LevelPattern::kSideCrossings);
  std::size_t done = 0;
  for (const PendingPickoff& pending : pending_pickoffs_) {
    const double tp = pending.time_s;
    if (tp > newest.time_s) break;
    // The crossings around tp: walk back from the newest (pick-offs sit at peak beat rate,
    // a few crossings back at most).
    std::uint64_t j = count_ - 1;
    while (j > oldest && at(j - 1).time_s > tp) --j;
    if (j == oldest || at(j).time_s < tp) {
      ++done;  // not bracketed: drop the sample
      continue;
    }
    // The level pattern's fit wants `side` crossings after tp; the sample waits for them.
    const bool all_in = count_ - j >= side;
    if (!all_in && !final) break;
    ++done;
    std::optional<LevelPattern::BeatAt> beat;
    if (all_in && j >= oldest + side) {
      const std::span<const Crossing> around = ring_span(j - side, 2 * side, scratch_.data());
      beat = pattern_.add(around, tp);
    }
    if (stripper_) continue;  // the angle comes from the edges; the pick-off only taught the pattern
    const Crossing& lo = at(j - 1);
    const Crossing& hi = at(j);
    const double span = hi.time_s - lo.time_s;
    const double f = span > 0.0 ? (tp - lo.time_s) / span : 0.0;
    // ψ from a cubic through the 16 crossings around tp at their true phases (the level
    // pattern taken out: the sample is then free of where in the fringe it fell), which
    // averages their timing noise; where the stream broke or ended, the line through the two
    // around it, each at its true phase.
    const double psi_lo = pattern_.phase_rad(lo.level);
    const double psi_hi = pattern_.phase_rad(hi.level);
    const double psi = beat ? beat->psi_rad : psi_lo + f * (psi_hi - psi_lo);
    const double beat_rate_rad_per_s = beat ? beat->rate_rad_per_s : span > 0.0 ? (psi_hi - psi_lo) / span : 0.0;
    // Sum of the steps applied at turnarounds before tp.
    double applied = 0.0;
    for (auto it = applied_.rbegin(); it != applied_.rend(); ++it) {
      if (it->first < tp) {
        applied = it->second;
        break;
      }
    }
    smoother_.push(AngleSample{gyro_, tp, psi, psi - applied, reset_pending_, counters_.resets}, beat_rate_rad_per_s,
                   dither_.fit_freq_hz(), out_angles_);
    reset_pending_ = false;
  }
  pending_pickoffs_.erase(pending_pickoffs_.begin(),
                          pending_pickoffs_.begin() + static_cast<std::ptrdiff_t>(done));
  // Keep only the latest applied sums (older pick-offs are resolved).
  if (applied_.size() > 8) applied_.erase(applied_.begin(), applied_.end() - 4);
}

void GyroCompensator::take(std::vector<TurnaroundRecord>& turns, std::vector<AngleSample>& angles) {
  turns.insert(turns.end(), out_turns_.begin(), out_turns_.end());
  angles.insert(angles.end(), out_angles_.begin(), out_angles_.end());
  if (stripper_) stripper_->take(angles);
  out_turns_.clear();
  out_angles_.clear();
}

}  // namespace rlgc
