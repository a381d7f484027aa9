// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/dither_stripper.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "rlgc/core/compensator/carrier_moments.hpp"
#include "rlgc/core/fixed_cholesky.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {
constexpr int kN = DitherStripper::kUnknowns;
using Vector = Eigen::Matrix<double, kN, 1>;
using Matrix = Eigen::Matrix<double, kN, kN>;

/// Two turnarounds further apart (or closer) than this fraction of half a period are not
/// one half cycle (a turnaround was lost): no window between them.
constexpr double kHalfCycleTolerance = 0.3;
/// A window is fitted only if its crossings reach this close (fraction of h) to both ends
/// and leave no hole wider than kMaxHole·h: the envelope polynomial must be pinned everywhere.
constexpr double kEndSlack = 0.1;
constexpr double kMaxHole = 0.25;
/// Crossings per unknown a window needs at least.
constexpr int kPointsPerUnknown = 4;
/// Crossings kept at most while no window is due (a stopped dither): bounded memory, 16 MB.
/// It must hold every crossing of the windows that wait for the dither's frequency at the
/// start (DitherMeter's first intervals): 64 half cycles of a 50 Hz dither are 0.64 s, when a
/// 28 cm gyro at 300 deg/s peak makes ≈ 1.3 M crossings a second. (2^16 lost the first
/// 0.15 s of windows of a 100 Hz dither, and the first 0.02 s at 300 deg/s.)
constexpr std::size_t kMaxPoints = std::size_t{1} << 20;
/// The dither's zero may lie this far (fraction of h) from the half cycle's midpoint; further
/// means the fit found no zero crossing there.
constexpr double kMaxRecentre = 0.05;
static_assert(kMaxHole - 2.0 * kMaxRecentre > kEndSlack,
              "a hole in a centring pass's window drops the sample's window too (solve_at)");
/// Half cycles that wait at most for the dither's frequency to be measured (the meter needs
/// 64 intervals; a dither it never measures must not grow the queue without bound).
constexpr std::size_t kMaxAwaiting = 256;
/// Newton steps to the dither's zero.
constexpr int kZeroIterations = 3;
/// Crossings the centring passes use (every n-th of the window's); the last pass, whose c₀ is
/// the sample, uses every crossing. The centre needs µs, not the last crossing's worth.
constexpr int kCentringPoints = 128;
/// Fits per window at most: the first at the half cycle's midpoint, the others re-centred.
constexpr int kPasses = 4;
/// A re-centring that moved the centre less than this fraction of h has converged: the next
/// pass is the sample's. Each pass moves the centre ≈ 200× less than the one before (the
/// default virtual gyro: medians 2.2 µs, 10 ns, 0.05 ns), so the centre stays ≈ 1 ns from the
/// converged one. On a 120-s recording the samples moved by at most 7e-5 arcsec (1/150 of
/// their median step) and the Allan ARW not at all; always stopping after one re-centring
/// moved them by up to 3e-3 arcsec and raised the ARW by 4 % (docs/performance.md).
constexpr double kRecentreConverged = 1e-4;
/// A fit started from the last window's zero samples at the zero it finds itself, without a
/// fit centred there, only where that zero lies within this fraction of h of its centre (2.5 ns
/// at 400 Hz): the carriers then turn by ωu₀ < 2e-6·π rad between the two centres. Measured on
/// 20 s of the default virtual gyro, exported, the samples' second differences against three
/// passes, the prediction then by the measured half period: with 1e-4 (the re-centring's end)
/// +20 % RMS in the first 0.5 s, where the measured dither frequency is still settling and the
/// zeros lay 28 ns (RMS) from their prediction, and +4 % to 2 s; with 2e-6 within 0.3 %
/// everywhere. Past 2 s the zero lay 0.5 ns (median, p90 1.4 ns) from its prediction. (A
/// prediction by the zeros' own spacing, predicted_centre, now misses by less from the start.)
constexpr double kSampleAtZeroWithin = 2e-6;
/// The weight of each new spacing between consecutive zeros in the spacing a prediction takes
/// (predicted_centre): 16 windows' memory, 20 ms at 400 Hz, averages a spacing's ≈ 0.7 ns of
/// noise down to ≈ 0.13 ns and follows a drifting dither.
constexpr double kZeroSpacingGain = 1.0 / 16.0;
/// A third harmonic whose amplitude (in the first pass, free) exceeds this fraction of the
/// fundamental's takes a second centring pass, with the harmonic following the first pass's
/// envelope, before the sample's, even when the first pass converged: the sample then follows
/// an envelope fitted with the harmonic as the sample models it. Measured (`rlgc simulate
/// --duration 20 --seed 1 --dither-distortion d`, the compensated Allan deviation's first
/// points against three passes from the midpoint): without that pass d = 0.003 and 0.01
/// (harmonic ≈ d/3 of the fundamental) within 0.2 %, d = 0.05 up to 40 % higher at 2τ₀ and
/// 8 % from 10 ms to 1 s; with it d = 0.05 and 0.1 read 0.68–0.75 and 0.28–0.36 of the
/// three passes (their midpoint start had not converged in four). A dither with no
/// distortion (the default virtual gyro: d = 0) keeps two passes.
constexpr double kHarmonicFollowsAbove = 1e-3;

// Column layout: c₀, c₁, amplitude, quadrature, harmonic, the two steps.
constexpr int kAmplitude = 2;
constexpr int kQuadrature = kAmplitude + DitherStripper::kAmplitudeDegree + 1;
constexpr int kHarmonic = kQuadrature + DitherStripper::kQuadratureDegree + 1;
static_assert(kHarmonic + DitherStripper::kHarmonicDegree + 1 == kN - 2, "the two step columns come last");

/// A fit's free third harmonic is large enough that the sample's fit must follow an envelope
/// fitted with it (kHarmonicFollowsAbove).
bool harmonic_needs_envelope(const Vector& psi) {
  return std::abs(psi[kHarmonic]) > kHarmonicFollowsAbove * std::abs(psi[kAmplitude]);
}

/// The dither's zero a fit centred at centre_s found u0_s from it is the half cycle's: within
/// kMaxRecentre·h of its turnarounds' midpoint, and the fit has a dither at all.
bool zero_is_the_half_cycles(double centre_s, double u0_s, double midpoint_s, double half_s, const Vector& psi) {
  return std::abs(centre_s + u0_s - midpoint_s) < kMaxRecentre * half_s && psi[kAmplitude] != 0.0;
}
/// A model column as CarrierMoments sees it: a combination of x^p·carrier terms.
struct Term {
  Carrier carrier;
  int power;
  double coefficient;
};
struct Column {
  std::array<Term, DitherStripper::kAmplitudeDegree + 1> terms{};
  int count = 0;
  void add(Carrier c, int p, double k) { terms[static_cast<std::size_t>(count++)] = Term{c, p, k}; }
};
static_assert(DitherStripper::kAmplitudeDegree <= CarrierMoments::kMaxSinPower &&
                  DitherStripper::kQuadratureDegree <= CarrierMoments::kMaxCosPower &&
                  DitherStripper::kAmplitudeDegree <= CarrierMoments::kMaxSin3Power &&
                  DitherStripper::kHarmonicDegree <= CarrierMoments::kMaxSin3Power,
              "the sums reach every power the model's columns need");

/// The columns other than the two steps (c₀, c₁, amplitude, quadrature, harmonic); the harmonic's first follows
/// the envelope's polynomial in x (its powers, normalised) when there is one.
std::array<Column, kN - 2> model_columns(const DitherStripper::Envelope* envelope) {
  std::array<Column, kN - 2> cols{};
  cols[0].add(Carrier::one, 0, 1.0);
  cols[1].add(Carrier::one, 1, 1.0);
  for (int j = 0; j <= DitherStripper::kAmplitudeDegree; ++j) {
    cols[static_cast<std::size_t>(kAmplitude + j)].add(Carrier::sin1, j, 1.0);
  }
  for (int j = 0; j <= DitherStripper::kQuadratureDegree; ++j) {
    cols[static_cast<std::size_t>(kQuadrature + j)].add(Carrier::cos1, j, 1.0);
  }
  for (int j = 0; j <= DitherStripper::kHarmonicDegree; ++j) {
    cols[static_cast<std::size_t>(kHarmonic + j)].add(Carrier::sin3, j, 1.0);
  }
  if (envelope != nullptr) {
    Column& first = cols[static_cast<std::size_t>(kHarmonic)];
    first.count = 0;
    const auto g = envelope->powers();
    for (int k = 0; k <= DitherStripper::kAmplitudeDegree; ++k) {
      first.add(Carrier::sin3, k, g[static_cast<std::size_t>(k)]);
    }
  }
  return cols;
}

template <typename F>
double combine(const Column& col, F&& f) {
  double v = 0.0;
  for (int i = 0; i < col.count; ++i) {
    const Term& t = col.terms[static_cast<std::size_t>(i)];
    v += t.coefficient * f(t.carrier, t.power);
  }
  return v;
}

/// A column's sum over the crossings `sums` hold.
double column_sum(const Column& col, const CarrierMoments::Sums& sums) {
  return combine(col, [&](Carrier f, int p) { return CarrierMoments::single(sums, f, p); });
}
}  // namespace

void DitherStripper::PointRing::grow(std::size_t at_least) {
  constexpr std::size_t kFirstCapacity = 4096;
  std::size_t capacity = buf_.empty() ? kFirstCapacity : 2 * buf_.size();
  while (capacity < at_least) capacity *= 2;  // a power of two: the index mask
  std::vector<Point> bigger(capacity);
  for (std::size_t i = 0; i < size_; ++i) bigger[i] = (*this)[i];
  buf_.swap(bigger);
  mask_ = buf_.size() - 1;
  head_ = 0;
}

std::size_t DitherStripper::PointRing::append_until(std::span<const Tick> ticks, std::size_t from, double tick_s,
                                                    std::int64_t level, int direction, double step_rad, double due_s,
                                                    std::size_t max_size) {
  Point* const buf = buf_.data();
  const std::size_t mask = mask_;
  std::size_t head = head_;
  std::size_t size = size_;
  std::size_t k = from;
  while (k < ticks.size()) {
    const double time_s = static_cast<double>(ticks[k]) * tick_s;
    const double psi_rad = static_cast<double>(level) * step_rad;
    level += direction;
    ++k;
    if (size == max_size) {
      head = (head + 1) & mask;
      --size;
    }
    buf[(head + size) & mask] = Point{time_s, psi_rad};
    ++size;
    if (time_s > due_s) break;
  }
  head_ = head;
  size_ = size;
  return k;
}

double DitherStripper::PointRing::widest_gap_s(std::size_t from, std::size_t to) const {
  // Four running maxima, each over every fourth gap, so that no gap waits on the one before
  // (one maximum made each crossing wait for the last comparison: 12 % of the fit's own
  // time). The maximum of the four is the maximum of all, whatever the order.
  constexpr std::size_t kLanes = 4;
  std::array<double, kLanes> widest{};
  const auto take = [](double w, double gap) { return w < gap ? gap : w; };  // std::max's choice, NaN included
  double previous = (*this)[from].time_s;
  const auto parts = spans();
  for (std::size_t part = 0, part_start = 0; part < parts.size(); part_start += parts[part].size(), ++part) {
    // This part's share of (from, to), by index into the whole.
    const std::size_t lo = std::max(from + 1, part_start);
    const std::size_t hi = std::min(to, part_start + parts[part].size());
    if (lo >= hi) continue;
    const Point* p = parts[part].data() + (lo - part_start);
    const std::size_t count = hi - lo;
    std::size_t k = 0;
    if (count >= kLanes) {
      widest[0] = take(widest[0], p[0].time_s - previous);
      for (; k + kLanes < count; k += kLanes) {
        widest[1] = take(widest[1], p[k + 1].time_s - p[k].time_s);
        widest[2] = take(widest[2], p[k + 2].time_s - p[k + 1].time_s);
        widest[3] = take(widest[3], p[k + 3].time_s - p[k + 2].time_s);
        widest[0] = take(widest[0], p[k + 4].time_s - p[k + 3].time_s);
      }
      previous = p[k].time_s;
      ++k;
    }
    for (; k < count; ++k) {
      widest[0] = take(widest[0], p[k].time_s - previous);
      previous = p[k].time_s;
    }
  }
  return take(take(widest[0], widest[1]), take(widest[2], widest[3]));
}

void DitherStripper::keep(double time_s, double psi_rad) {
  ++crossings_;
  points_.push_back(Point{time_s, psi_rad});
  if (points_.size() > kMaxPoints) points_.pop_front();
}

void DitherStripper::on_crossing(double time_s, double psi_rad) {
  keep(time_s, psi_rad);
  fit_due(time_s);
}

double DitherStripper::next_fit_after_s() const {
  if (pending_.empty() || !(pending_.front().omega_rad_per_s > 0.0)) return std::numeric_limits<double>::infinity();
  return pending_.front().centre_s + (1.0 + kMaxRecentre) * pending_.front().half_s;
}

void DitherStripper::fit_due(double time_s) {
  while (time_s > next_fit_after_s()) {
    fit(pending_.front());
    pending_.pop_front();
    trim();
  }
}

void DitherStripper::on_crossings(std::span<const Tick> ticks, double tick_s, std::int64_t first_level, int direction,
                                  double step_rad) {
  // What on_crossing of each gives: every crossing kept (at most kMaxPoints), and the windows
  // due fitted as soon as a crossing passes them.
  std::size_t k = 0;
  while (k < ticks.size()) {
    const double due_s = next_fit_after_s();
    points_.reserve(std::min(points_.size() + (ticks.size() - k), kMaxPoints));
    const std::size_t end = points_.append_until(ticks, k, tick_s, first_level + static_cast<std::int64_t>(k) * direction,
                                                 direction, step_rad, due_s, kMaxPoints);
    crossings_ += end - k;
    k = end;
    const double last_s = points_.back().time_s;
    if (last_s > due_s) fit_due(last_s);
  }
}

bool DitherStripper::take_frequency(Window& w, double dither_freq_hz) {
  const double half_period = 0.5 / dither_freq_hz;
  const double interval = w.turn_after_s - w.turn_before_s;
  if (!(std::abs(interval - half_period) < kHalfCycleTolerance * half_period)) return false;
  w.half_s = half_period;
  w.omega_rad_per_s = kTwoPi * dither_freq_hz;
  return true;
}

void DitherStripper::on_turnaround(double time_s, double applied_sum_rad, double dither_freq_hz) {
  if (dither_freq_hz > 0.0 && awaiting_ > 0) {
    // The frequency has just been measured: the half cycles that waited for it take it, or
    // are no half cycle at all by it (a lost turnaround) and leave.
    std::deque<Window> kept;
    for (Window& w : pending_) {
      if (w.omega_rad_per_s > 0.0 || take_frequency(w, dither_freq_hz)) kept.push_back(w);
    }
    pending_.swap(kept);
    awaiting_ = 0;
  }
  if (!turns_.empty()) {
    Window w{0.5 * (time_s + turns_.back().time_s), time_s - turns_.back().time_s, 0.0, turns_.back().time_s, time_s};
    if (dither_freq_hz > 0.0) {
      if (take_frequency(w, dither_freq_hz)) pending_.push_back(w);
    } else if (w.half_s > 0.0) {
      // Not measured yet (the meter's first intervals): the half cycle waits for the
      // frequency rather than being lost, its extent meanwhile the interval itself, so that
      // trim() keeps the crossings it will need. A dither never measured leaves no more than
      // kMaxAwaiting waiting.
      pending_.push_back(w);
      if (++awaiting_ > kMaxAwaiting) {
        pending_.pop_front();
        --awaiting_;
        ++dropped_;
      }
    }
  }
  turns_.push_back(Turn{time_s, applied_sum_rad});
  trim();
}

void DitherStripper::on_reset(std::uint64_t segment) {
  dropped_ += pending_.size();
  awaiting_ = 0;
  points_.clear();
  turns_.clear();
  pending_.clear();
  base_applied_rad_ = 0.0;
  last_turn_after_s_ = std::numeric_limits<double>::quiet_NaN();
  last_prediction_held_ = false;
  zero_spacing_s_ = std::numeric_limits<double>::quiet_NaN();
  segment_ = segment;
  after_reset_ = true;
}

void DitherStripper::trim() {
  // The oldest crossing and turnaround a later window can need: the next pending window's
  // start, as far back as its re-centring may move it; with none pending, half a cycle
  // before the latest turnaround (the window it opens with the next one starts a quarter
  // period before it).
  double keep_from = 0.0;
  if (!pending_.empty()) {
    keep_from = pending_.front().centre_s - (1.0 + kMaxRecentre) * pending_.front().half_s;
  } else if (turns_.size() >= 2) {
    const double last_interval = turns_.back().time_s - turns_[turns_.size() - 2].time_s;
    keep_from = turns_.back().time_s - last_interval;
  } else {
    return;
  }
  // The crossings come in time order (a lane's edges are the card's stamps in order): the
  // first to keep is found by bisection, not by a test per crossing let go.
  const std::size_t lo = points_.first_not_before(keep_from);
  points_.drop_front(lo);
  // The last turnaround before keep_from stays: it gives S at the window's start.
  while (turns_.size() > 1 && turns_[1].time_s < keep_from) {
    base_applied_rad_ = turns_.front().applied_sum_rad;
    turns_.pop_front();
  }
}

std::array<double, DitherStripper::kAmplitudeDegree + 1> DitherStripper::Envelope::powers() const {
  // Σ_j a_j·(x + d)^j expanded by the binomial rule, each power of d built up along j.
  std::array<double, kAmplitudeDegree + 1> g{};
  for (int k = 0; k <= kAmplitudeDegree; ++k) {
    double binomial_shift = 1.0;  // C(j, k)·d^(j−k), from j = k up
    for (int j = k; j <= kAmplitudeDegree; ++j) {
      g[static_cast<std::size_t>(k)] += amplitude[static_cast<std::size_t>(j)] * binomial_shift;
      binomial_shift *= x_shift * static_cast<double>(j + 1) / static_cast<double>(j + 1 - k);
    }
    g[static_cast<std::size_t>(k)] /= amplitude[0];
  }
  return g;
}

std::optional<DitherStripper::Solution> DitherStripper::solve_at(const Window& w, double centre_s,
                                                                  const Envelope* envelope, int stride,
                                                                  Pass pass) const {
  const bool sample = pass != Pass::centring;
  const double half_s = w.half_s;
  const double omega_rad_per_s = w.omega_rad_per_s;
  const double start = centre_s - half_s;
  const double end = centre_s + half_s;
  // The crossings between two turnarounds form a run: the step columns and the applied sum S
  // are constant over it, so their entries are the run's single sums.
  CarrierMoments moments(omega_rad_per_s, half_s);
  CarrierMoments::Sums before;  // the runs before the window's first turnaround
  CarrierMoments::Sums after;   // … and after its second
  CarrierMoments::Sums applied_weighted;  // Σ over runs of (S − S_ref)·(the run's sums)
  double before_applied = 0.0;
  double after_applied = 0.0;
  bool run_open = false;
  bool run_before = false;
  bool run_after = false;
  double run_applied = 0.0;
  std::int16_t run_turn = -1;
  Solution out;
  const auto cols = model_columns(envelope);
  // Each run's column sums v_r, for its weight in c₀ of S (EdgeFit), in the sample's pass
  // only; beyond kMaxRuns only the second right-hand side gives it.
  std::array<Vector, EdgeFit::kMaxRuns> run_columns;
  constexpr int kBefore = kN - 2;
  constexpr int kAfter = kN - 1;
  const auto close_run = [&] {
    const CarrierMoments::Sums run = moments.end_run();
    const double rows = CarrierMoments::single(run, Carrier::one, 0);
    if (run_before) {
      before += run;
      before_applied += run_applied * rows;
    }
    if (run_after) {
      after += run;
      after_applied += run_applied * rows;
    }
    applied_weighted.add_scaled(run, run_applied);
    if (out.runs < EdgeFit::kMaxRuns) {
      if (sample) {
        Vector& v = run_columns[static_cast<std::size_t>(out.runs)];
        for (int j = 0; j < kN - 2; ++j) v[j] = column_sum(cols[static_cast<std::size_t>(j)], run);
        v[kBefore] = run_before ? -rows : 0.0;
        v[kAfter] = run_after ? rows : 0.0;
      }
      out.run_turn[static_cast<std::size_t>(out.runs)] = run_turn;
    }
    ++out.runs;
  };
  int n = 0;
  std::size_t turn = 0;  // index of the first turnaround after the current point
  double applied = base_applied_rad_;
  // The window's crossings, [from, to) of those kept (in time order: found by bisection).
  const std::size_t from = points_.first_not_before(start);
  const std::size_t to = points_.first_after(end, from);
  const auto in_window = static_cast<int>(to - from);
  // Coverage is judged on every crossing, in a loop of its own whose few figures stay in
  // registers (inside the fitting loop the widest hole's max went through memory, a store
  // and a reload per crossing, ≈ a quarter of this function's time, and the crossings the
  // centring passes skip were visited one by one). The hole is judged on the sample's window
  // only. Every centre is within kMaxRecentre·h of the midpoint, so a centring pass's window
  // is the sample's within 2·kMaxRecentre·h: a hole wider than kMaxHole·h in it lies in the
  // sample's window whole, or leaves that window an end more than (kMaxHole −
  // 2·kMaxRecentre)·h > kEndSlack·h from its crossings. The same windows are dropped.
  // (Every pass scanning the whole window for it was ≈ 5 % of a fitted replay's profile.)
  double first = 0.0;
  double last = 0.0;
  double widest_hole = 0.0;
  if (in_window > 0) {
    first = points_[from].time_s;
    last = points_[to - 1].time_s;
    if (sample) widest_hole = points_.widest_gap_s(from, to);
  }
  // The fit takes the window's first crossing, then every stride-th. A run can change only
  // where a crossing passes a turnaround (S changes after it; the steps' columns at the
  // window's two), or where the ring's storage wraps: those indices, found by bisection,
  // cut [from, to) into segments, each looped over with nothing but its rows to form. (With a
  // test per crossing for a new run and a turnaround passed, the non-LTO replay of a 120-s
  // recording took 2.43 s instead of 2.22.)
  constexpr std::size_t kMaxCuts = 8;
  std::array<std::size_t, kMaxCuts> cuts{};  // ascending, each once
  std::size_t n_cuts = 0;
  bool cuts_overflow = false;  // more than a half cycle's window holds: a segment per crossing
  const auto cut_at = [&](std::size_t index) {
    if (index <= from || index >= to) return;
    std::size_t i = 0;
    while (i < n_cuts && cuts[i] < index) ++i;
    if (i < n_cuts && cuts[i] == index) return;
    if (n_cuts == kMaxCuts) {
      cuts_overflow = true;
      return;
    }
    for (std::size_t j = n_cuts; j > i; --j) cuts[j] = cuts[j - 1];
    cuts[i] = index;
    ++n_cuts;
  };
  const auto parts = points_.spans();
  cut_at(parts[0].size());
  cut_at(points_.first_not_before(w.turn_before_s));
  cut_at(points_.first_after(w.turn_after_s, from));
  for (const Turn& t : turns_) cut_at(points_.first_after(t.time_s, from));
  const auto s_stride = static_cast<std::size_t>(stride);
  std::size_t k = from;
  std::size_t next_cut = 0;
  while (k < to) {
    std::size_t seg_end = k + 1;
    if (!cuts_overflow) {
      while (next_cut < n_cuts && cuts[next_cut] <= k) ++next_cut;
      seg_end = next_cut < n_cuts ? cuts[next_cut] : to;
    }
    const Point& first_point = points_[k];
    while (turn < turns_.size() && turns_[turn].time_s < first_point.time_s) applied = turns_[turn++].applied_sum_rad;
    if (n == 0) {
      out.psi_ref_rad = first_point.psi_rad;
      out.applied_ref_rad = applied;
    }
    // The lock-in's phase steps at the two turnarounds: c₀ is the level between them, the
    // one a pick-off at the dither's zero would read.
    const bool is_before = first_point.time_s < w.turn_before_s;
    const bool is_after = first_point.time_s > w.turn_after_s;
    const double applied_rel = applied - out.applied_ref_rad;
    if (!run_open || is_before != run_before || is_after != run_after || applied_rel != run_applied) {
      if (run_open) close_run();
      // A record names the run's turnaround in 16 bits; past that (never in a half cycle's
      // window) the run count is made too large for one, and the window is refitted.
      if (turn > static_cast<std::size_t>(std::numeric_limits<std::int16_t>::max())) out.runs = EdgeFit::kMaxRuns + 1;
      run_turn = static_cast<std::int16_t>(static_cast<std::ptrdiff_t>(turn) - 1);
      run_open = true;
      run_before = is_before;
      run_after = is_after;
      run_applied = applied_rel;
    }
    // The segment lies in one part of the ring.
    const std::size_t part = k < parts[0].size() ? 0 : 1;
    const Point* points = parts[part].data();
    const std::size_t part_start = part == 0 ? 0 : parts[0].size();
    const std::size_t added =
        moments.add_phases(points + (k - part_start), seg_end - k, s_stride, centre_s, out.psi_ref_rad);
    n += static_cast<int>(added);
    k += added * s_stride;
  }
  if (run_open) close_run();
  const bool covered = n >= kPointsPerUnknown * kN && first - start < kEndSlack * half_s &&
                       end - last < kEndSlack * half_s && widest_hole < kMaxHole * half_s;
  if (!covered) return std::nullopt;
  out.points = in_window;
  // The normal equations' lower triangle from the sums; the before-step column is −1 on its
  // crossings, the after-step +1, and they share none.
  const CarrierMoments::Sums& total = moments.total();
  Matrix ata;
  Vector aty;
  Vector ats;
  for (int j = 0; j < kN - 2; ++j) {
    const Column& cj = cols[static_cast<std::size_t>(j)];
    for (int i = j; i < kN - 2; ++i) {
      const Column& ci = cols[static_cast<std::size_t>(i)];
      ata(i, j) = combine(ci, [&](Carrier f, int p) {
        return combine(cj, [&](Carrier g, int q) { return CarrierMoments::product(total, f, p, g, q); });
      });
    }
    ata(kBefore, j) = -column_sum(cj, before);
    ata(kAfter, j) = column_sum(cj, after);
    aty[j] = combine(cj, [&](Carrier f, int p) { return CarrierMoments::with_psi(total, f, p); });
    ats[j] = column_sum(cj, applied_weighted);
  }
  ata(kBefore, kBefore) = CarrierMoments::single(before, Carrier::one, 0);
  ata(kAfter, kBefore) = 0.0;
  ata(kAfter, kAfter) = CarrierMoments::single(after, Carrier::one, 0);
  aty[kBefore] = -CarrierMoments::with_psi(before, Carrier::one, 0);
  aty[kAfter] = CarrierMoments::with_psi(after, Carrier::one, 0);
  ats[kBefore] = -before_applied;
  ats[kAfter] = after_applied;
  // L·D·Lᵀ unrolled at its fixed size (Eigen's LLT and its triangular solves with run-time
  // bounds were ≈ 3 % of `rlgc simulate`).
  const FixedCholesky<kN> llt(ata);
  if (!llt.ok()) return std::nullopt;
  out.psi = llt.solve(aty);
  if (!sample) return out;
  // The sample is the dither-free part, c₀ + c₁·x between the turnarounds (where the steps'
  // columns are 0), at x0: the fit's centre, or the dither's zero it finds. Within
  // kSampleAtZeroWithin·h of the centre, a fit centred on that zero gives the same to far
  // below the sample's noise: the model's polynomials span the same functions about either
  // centre, and the carriers' turn by ωu₀ leaves only the envelope's curvature times ωu₀
  // outside the quadrature part's span.
  double x0 = 0.0;
  if (pass == Pass::sample_at_zero) {
    const double u0 = dither_zero_offset_s(out.psi, half_s, omega_rad_per_s, envelope);
    const bool harmonic_settled = envelope != nullptr || !harmonic_needs_envelope(out.psi);
    if (!(std::abs(u0) < kSampleAtZeroWithin * half_s) ||
        !zero_is_the_half_cycles(centre_s, u0, w.centre_s, half_s, out.psi) || !harmonic_settled) {
      return out;  // not at_zero: fitted again, centred on u0
    }
    out.at_zero = true;
    out.zero_offset_s = u0;
    x0 = u0 / half_s;
  }
  out.sample_rad = out.psi[0] + x0 * out.psi[1];
  if (out.runs > EdgeFit::kMaxRuns) {
    const Vector c = llt.solve(ats);
    out.c0_applied_rad = c[0] + x0 * c[1] + out.applied_ref_rad;
    return out;
  }
  // The sample of S − S_0 is Σ_r (S_r − S_0)·aᵀ(AᵀA)⁻¹v_r with a = e₀ + x0·e₁ (c₀ + c₁·x0),
  // v_r run r's column sums: its weight is z·v_r with z = (AᵀA)⁻¹a, one solve for every run.
  Vector sampled_at = Vector::Unit(0);
  sampled_at[1] = x0;
  const Vector z = llt.solve(sampled_at);
  for (int r = 0; r < out.runs; ++r) {
    out.run_weight[static_cast<std::size_t>(r)] = z.dot(run_columns[static_cast<std::size_t>(r)]);
  }
  return out;
}

double DitherStripper::applied_in(std::int16_t turn) const {
  return turn < 0 ? base_applied_rad_ : turns_[static_cast<std::size_t>(turn)].applied_sum_rad;
}

double DitherStripper::c0_applied(const EdgeFit& f) const {
  const double s0 = applied_in(f.run_turn[0]);
  double rel = 0.0;
  for (int r = 0; r < f.runs; ++r) {
    rel += f.run_weight[static_cast<std::size_t>(r)] * (applied_in(f.run_turn[static_cast<std::size_t>(r)]) - s0);
  }
  return rel + s0;
}

double DitherStripper::dither_zero_offset_s(const Vector& sol, double half_s, double omega_rad_per_s,
                                            const Envelope* envelope) {
  // The fitted dither, every column but c₀, c₁ and the steps, is D(u) = A(x)·sin ωu +
  // Q(x)·cos ωu + H(x)·sin 3ωu with x = u/h: its three polynomials are gathered from the
  // columns once, and Newton from u = 0 (the zero is µs away) takes D and its slope by Horner
  // and one sin, cos per step. (Evaluating every column's term by std::pow, with a central
  // difference for the slope, took nine of each: ≈ 8 % of a fitted replay's time.)
  constexpr int kDegree = std::max({kAmplitudeDegree, kQuadratureDegree, kHarmonicDegree});
  using Poly = std::array<double, kDegree + 1>;
  Poly amplitude{};
  Poly quadrature{};
  Poly harmonic{};
  const auto cols = model_columns(envelope);
  for (int j = kAmplitude; j < kN - 2; ++j) {
    const Column& col = cols[static_cast<std::size_t>(j)];
    for (int i = 0; i < col.count; ++i) {
      const Term& t = col.terms[static_cast<std::size_t>(i)];
      assert(t.carrier != Carrier::one && "the dither's columns carry sin, cos or sin 3");
      Poly* poly = t.carrier == Carrier::sin1 ? &amplitude : t.carrier == Carrier::cos1 ? &quadrature : &harmonic;
      (*poly)[static_cast<std::size_t>(t.power)] += sol[j] * t.coefficient;
    }
  }
  // p(x) and dp/dx by Horner.
  struct ValueSlope {
    double value;
    double slope;
  };
  const auto horner = [](const Poly& p, double x) {
    ValueSlope v{p[kDegree], 0.0};
    for (int k = kDegree - 1; k >= 0; --k) {
      v.slope = v.slope * x + v.value;
      v.value = v.value * x + p[static_cast<std::size_t>(k)];
    }
    return v;
  };
  const double inv_half = 1.0 / half_s;
  double u = 0.0;
  for (int it = 0; it < kZeroIterations; ++it) {
    const double x = u * inv_half;
    const double s = std::sin(omega_rad_per_s * u);
    const double c = std::cos(omega_rad_per_s * u);
    const double s3 = s * (3.0 - 4.0 * s * s);  // sin 3ωu
    const double c3 = c * (4.0 * c * c - 3.0);  // cos 3ωu
    const ValueSlope a = horner(amplitude, x);
    const ValueSlope q = horner(quadrature, x);
    const ValueSlope hm = horner(harmonic, x);
    const double d = a.value * s + q.value * c + hm.value * s3;
    const double slope = inv_half * (a.slope * s + q.slope * c + hm.slope * s3) +
                         omega_rad_per_s * (a.value * c - q.value * s + 3.0 * hm.value * c3);
    if (!(std::abs(slope) > 0.0)) return 0.0;
    u -= d / slope;
  }
  return u;
}

std::optional<double> DitherStripper::predicted_centre(const Window& w) const {
  // The dither's zeros come half a period apart: the last window's zero, if it was the half
  // cycle just before, places this one's far more closely than the midpoint of its
  // turnarounds, whose times the slow crossings around each make uncertain and a changing
  // amplitude puts asymmetrically (the default virtual gyro: a fit at the midpoint finds the
  // zero 2.2 µs away, at the prediction 1.5 ns, medians). Where the last prediction held, a
  // fit from this one is then the sample's, taken at the zero it finds (fit_afresh): one fit
  // a window instead of three.
  // The zeros' own spacing where it is known: the measured frequency is a mean since the
  // start, which lags a dither whose frequency is still settling or drifts (the default
  // virtual gyro's first 0.25 s: its half period 8 ns off, the zeros 28 ns (RMS) from a
  // prediction by it).
  if (!(last_turn_after_s_ == w.turn_before_s)) return std::nullopt;
  const double predicted = last_zero_s_ + (std::isnan(zero_spacing_s_) ? w.half_s : zero_spacing_s_);
  if (!(std::abs(predicted - w.centre_s) < kMaxRecentre * w.half_s)) return std::nullopt;
  return predicted;
}

void DitherStripper::fit(const Window& told) {
  // The carrier's frequency, like the prediction's spacing, is the zeros' own where it is
  // known: the measured frequency is a mean since the start, and the fit is sharp on its
  // carrier (a carrier 0.01 Hz off a 400 Hz dither whose amplitude moves, 25 ppm, raised the
  // default virtual gyro's compensated Allan deviation by 44 % at 1.25 ms and 16 % at 0.64 s;
  // 0.05 Hz, 3 to 5-fold), where a dither's resonance moves by that as the gyro warms.
  Window w = told;
  if (!std::isnan(zero_spacing_s_)) w.omega_rad_per_s = kPi / zero_spacing_s_;
  EdgeFit f;
  f.crossings = crossings_;
  f.last_psi_rad = points_.empty() ? 0.0 : points_.back().psi_rad;
  f.turn_before_s = w.turn_before_s;
  f.turn_after_s = w.turn_after_s;
  f.omega_rad_per_s = w.omega_rad_per_s;
  double c0_applied_rad = 0.0;
  if (const EdgeFit* earlier = fit_from_feed(f, w.centre_s)) {
    f = *earlier;
    feed_->pop();
    ++from_feed_;
  } else {
    fit_afresh(w, f, c0_applied_rad);
  }
  if (log_ != nullptr) log_->on_fit(f);
  if (f.outcome == EdgeFit::Outcome::dropped) {
    ++dropped_;
    return;
  }
  if (last_turn_after_s_ == f.turn_before_s) {
    const double spacing = f.centre_s - last_zero_s_;
    if (std::abs(spacing - w.half_s) < kMaxRecentre * w.half_s) {
      zero_spacing_s_ =
          std::isnan(zero_spacing_s_) ? spacing : zero_spacing_s_ + kZeroSpacingGain * (spacing - zero_spacing_s_);
    }
  }
  last_zero_s_ = f.centre_s;
  last_turn_after_s_ = f.turn_after_s;
  last_prediction_held_ = f.prediction_held;
  last_window_points_ = f.points;
  if (f.outcome == EdgeFit::Outcome::sample) c0_applied_rad = c0_applied(f);
  out_.push_back(AngleSample{gyro_, f.centre_s, f.c0_psi_rad, f.c0_psi_rad - c0_applied_rad, after_reset_, segment_});
  after_reset_ = false;
  ++fitted_;
}

const EdgeFit* DitherStripper::fit_from_feed(const EdgeFit& window, double centre_s) {
  if (feed_ == nullptr || feed_ended_s_) return nullptr;
  const EdgeFit* earlier = feed_->peek();
  if (earlier != nullptr && earlier->same_window(window)) {
    if (earlier->outcome != EdgeFit::Outcome::refit) return earlier;
    feed_->pop();  // its record could not carry it: fitted here, the feed read on
    return nullptr;
  }
  feed_ended_s_ = centre_s;
  return nullptr;
}

void DitherStripper::fit_afresh(const Window& w, EdgeFit& f, double& c0_applied_rad) {
  // The half cycle's midpoint is only near the dither's zero (the two turnarounds of a
  // changing amplitude sit asymmetrically, µs off): the fit is centred again on the zero
  // each pass finds, where the quadrature parts it does not model are smallest, and the
  // third harmonic then follows the amplitude the pass before found.
  // Started from the last window's zero (predicted_centre) where the last window's own
  // prediction held (its zero within kSampleAtZeroWithin·h of it), the first fit is the
  // sample's, over every crossing, and samples at the zero it finds when that holds again
  // and the third harmonic needs no envelope of its own; the passes go on from that fit
  // otherwise. A dither whose zeros keep straying from their predictions (its phase wanders,
  // or detector noise moves the zeros the fits find) is centred first on every stride-th
  // crossing, as from the midpoint, and not fitted twice over every crossing.
  // (Always centring first gave the same Allan deviations within 0.2 % at two fits a window,
  // `rlgc simulate` 4 % slower; docs/compensator.md.)
  const std::optional<double> predicted = predicted_centre(w);
  double centre = predicted.value_or(w.centre_s);
  const int stride = std::max(1, last_window_points_ / kCentringPoints);
  const bool one_fit = predicted && last_prediction_held_;
  const Pass first = one_fit ? Pass::sample_at_zero : kPasses == 1 ? Pass::sample_here : Pass::centring;
  std::optional<Solution> s = solve_at(w, centre, nullptr, first == Pass::centring ? stride : 1, first);
  ++passes_;
  bool held = one_fit && s && s->at_zero;
  std::optional<Envelope> envelope;
  for (int pass = 1; s && !s->at_zero && pass < kPasses; ++pass) {
    const double u0 = dither_zero_offset_s(s->psi, w.half_s, w.omega_rad_per_s, envelope ? &*envelope : nullptr);
    if (!zero_is_the_half_cycles(centre, u0, w.centre_s, w.half_s, s->psi)) {
      s.reset();
      break;
    }
    Envelope next;
    next.x_shift = u0 / w.half_s;
    for (int j = 0; j <= kAmplitudeDegree; ++j) next.amplitude[static_cast<std::size_t>(j)] = s->psi[kAmplitude + j];
    envelope = next;
    centre += u0;
    // The sample's pass needs the harmonic following an envelope that was itself fitted with
    // it, where the dither has a harmonic to speak of (kHarmonicFollowsAbove).
    const bool envelope_settled = pass > 1 || !harmonic_needs_envelope(s->psi);
    const bool last = pass + 1 == kPasses || (std::abs(u0) < kRecentreConverged * w.half_s && envelope_settled);
    // A first pass from the prediction that found the zero where a single fit samples, with no
    // harmonic needing its envelope's pass: the next window is fitted once.
    if (predicted && pass == 1 && !one_fit) held = std::abs(u0) < kSampleAtZeroWithin * w.half_s && envelope_settled;
    s = solve_at(w, centre, &*envelope, last ? 1 : stride, last ? Pass::sample_here : Pass::centring);
    ++passes_;
    if (last) break;
  }
  if (!s) {
    f.outcome = EdgeFit::Outcome::dropped;
    return;
  }
  if (s->at_zero) centre += s->zero_offset_s;
  f.prediction_held = held;
  f.points = s->points;
  f.centre_s = centre;
  f.c0_psi_rad = s->sample_rad + s->psi_ref_rad;
  if (s->runs > EdgeFit::kMaxRuns) {
    f.outcome = EdgeFit::Outcome::refit;
    c0_applied_rad = s->c0_applied_rad;
    return;
  }
  f.outcome = EdgeFit::Outcome::sample;
  f.runs = static_cast<std::uint8_t>(s->runs);
  f.run_turn = s->run_turn;
  f.run_weight = s->run_weight;
}

void DitherStripper::take(std::vector<AngleSample>& out) {
  out.insert(out.end(), out_.begin(), out_.end());
  out_.clear();
}

}  // namespace rlgc
