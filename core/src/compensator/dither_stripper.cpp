// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/dither_stripper.hpp"

#include <cmath>

#include <Eigen/Dense>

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
/// Crossings kept at most while no turnaround comes (a stopped dither): bounded memory.
constexpr std::size_t kMaxPoints = std::size_t{1} << 16;
/// The dither's zero may lie this far (fraction of h) from the half cycle's midpoint; further
/// means the fit found no zero crossing there.
constexpr double kMaxRecentre = 0.05;
/// Newton steps to the dither's zero.
constexpr int kZeroIterations = 3;
/// Crossings the centring passes use (every n-th of the window's); the last pass, whose c₀ is
/// the sample, uses every crossing. The centre needs µs, not the last crossing's worth.
constexpr int kCentringPoints = 128;
/// Fits per window: the first at the half cycle's midpoint, the others re-centred.
constexpr int kPasses = 4;

// Column layout: c₀, c₁, amplitude, quadrature, harmonic, the two steps.
constexpr int kAmplitude = 2;
constexpr int kQuadrature = kAmplitude + DitherStripper::kAmplitudeDegree + 1;
constexpr int kHarmonic = kQuadrature + DitherStripper::kQuadratureDegree + 1;
static_assert(kHarmonic + DitherStripper::kHarmonicDegree + 1 == kN - 2, "the two step columns come last");
static_assert(DitherStripper::kAmplitudeDegree >= DitherStripper::kQuadratureDegree &&
                  DitherStripper::kAmplitudeDegree >= DitherStripper::kHarmonicDegree,
              "one loop over the amplitude's powers fills every envelope");

/// The model's regressors at x = u/h with s = sin ωu, c = cos ωu; the step columns are set
/// by the caller. With `envelope`, the third harmonic's first column follows the
/// fundamental's amplitude (its shape from an earlier pass), the others correct it.
template <typename Row>
void fill_row(Row&& r, double x, double s, double c, const DitherStripper::Envelope* envelope) {
  r[0] = 1.0;
  r[1] = x;
  const double s3 = s * (3.0 - 4.0 * s * s);  // sin 3ωu
  double xp = 1.0;
  for (int j = 0; j <= DitherStripper::kAmplitudeDegree; ++j) {
    r[kAmplitude + j] = xp * s;
    if (j <= DitherStripper::kQuadratureDegree) r[kQuadrature + j] = xp * c;
    if (j <= DitherStripper::kHarmonicDegree) r[kHarmonic + j] = xp * s3;
    xp *= x;
  }
  if (envelope != nullptr) r[kHarmonic] *= envelope->relative_at(x);
}

Vector row_at(double u_s, double inv_half_s, double omega, const DitherStripper::Envelope* envelope = nullptr) {
  Vector r = Vector::Zero();
  fill_row(r, u_s * inv_half_s, std::sin(omega * u_s), std::cos(omega * u_s), envelope);
  return r;
}

/// sin ωu and cos ωu along ascending u, each from the last by the angle-sum rule: the
/// crossings are µs apart, so the rotation's own sin and cos are short Taylor series, and a
/// window's thousand crossings then cost no library sincos each (18 % of the edge-angle
/// benchmark's profile when they did). Re-anchored on an exact sincos every kAnchorSteps so
/// that rounding cannot accumulate, and wherever a step is too large for the series.
class CarrierRotor {
 public:
  explicit CarrierRotor(double omega_rad_per_s) : omega_(omega_rad_per_s) {}

  void advance(double u_s) {
    const double d = omega_ * (u_s - u_s_);
    u_s_ = u_s;
    if (steps_ == 0 || std::abs(d) > kMaxSeriesStep_rad) {
      anchor();
      return;
    }
    // sin d, cos d to d⁹/9! ≈ 3e-15 at the largest step.
    const double d2 = d * d;
    const double sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
    const double cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
    const double s = s_ * cd + c_ * sd;
    c_ = c_ * cd - s_ * sd;
    s_ = s;
    if (++steps_ == kAnchorSteps) steps_ = 0;
  }
  [[nodiscard]] double sin() const { return s_; }
  [[nodiscard]] double cos() const { return c_; }

 private:
  static constexpr double kMaxSeriesStep_rad = 0.1;
  static constexpr int kAnchorSteps = 256;
  void anchor() {
    s_ = std::sin(omega_ * u_s_);
    c_ = std::cos(omega_ * u_s_);
    steps_ = 1;
  }
  double omega_;
  double u_s_ = 0.0;
  double s_ = 0.0;
  double c_ = 1.0;
  int steps_ = 0;
};

/// Rows gathered per block: the normal equations (and both right-hand sides, as two more
/// columns) are accumulated as XᵀX of a block of rows instead of one rank-1 update per
/// crossing (26 % of the profile when it was; 3.1 → 5.1 M events/s with both changes,
/// bench_compensator, the fitted samples identical to 1e-6 rad), XᵀX as dot products of the
/// block's contiguous columns (7.7 → 10.2 M events/s against Eigen's rankUpdate, which packed
/// each block for its general kernel; figures moved by rounding, ≤ 1.7e-10 relative).
constexpr int kBlockRows = 64;
constexpr int kPsiColumn = kN;
constexpr int kAppliedColumn = kN + 1;
constexpr int kBlockColumns = kN + 2;
using Block = Eigen::Matrix<double, kBlockRows, kBlockColumns, Eigen::ColMajor>;
using Gram = Eigen::Matrix<double, kBlockColumns, kBlockColumns>;
}  // namespace

void DitherStripper::on_crossing(double time_s, double psi_rad) {
  points_.push_back(Point{time_s, psi_rad});
  if (points_.size() > kMaxPoints) points_.pop_front();
  while (!pending_.empty() && time_s > pending_.front().centre_s + (1.0 + kMaxRecentre) * pending_.front().half_s) {
    fit(pending_.front());
    pending_.pop_front();
    trim();
  }
}

void DitherStripper::on_turnaround(double time_s, double applied_sum_rad, double dither_freq_hz) {
  if (!turns_.empty() && dither_freq_hz > 0.0) {
    const double half_period = 0.5 / dither_freq_hz;
    const double interval = time_s - turns_.back().time_s;
    if (std::abs(interval - half_period) < kHalfCycleTolerance * half_period) {
      const double centre = 0.5 * (time_s + turns_.back().time_s);
      pending_.push_back(Window{centre, half_period, kTwoPi * dither_freq_hz, turns_.back().time_s, time_s});
    }
  }
  turns_.push_back(Turn{time_s, applied_sum_rad});
  trim();
}

void DitherStripper::on_reset(std::uint64_t segment) {
  dropped_ += pending_.size();
  points_.clear();
  turns_.clear();
  pending_.clear();
  base_applied_rad_ = 0.0;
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
  while (!points_.empty() && points_.front().time_s < keep_from) points_.pop_front();
  // The last turnaround before keep_from stays: it gives S at the window's start.
  while (turns_.size() > 1 && turns_[1].time_s < keep_from) {
    base_applied_rad_ = turns_.front().applied_sum_rad;
    turns_.pop_front();
  }
}

double DitherStripper::Envelope::relative_at(double x) const {
  // Horner in the earlier pass's coordinate, normalised to its value at that pass's centre.
  const double xe = x + x_shift;
  double v = 0.0;
  for (int j = kAmplitudeDegree; j >= 0; --j) v = v * xe + amplitude[static_cast<std::size_t>(j)];
  return v / amplitude[0];
}

std::optional<DitherStripper::Solution> DitherStripper::solve_at(const Window& w, double centre_s,
                                                                  const Envelope* envelope, int stride) const {
  const double half_s = w.half_s;
  const double omega_rad_per_s = w.omega_rad_per_s;
  const double start = centre_s - half_s;
  const double end = centre_s + half_s;
  const double inv_half = 1.0 / half_s;
  Gram gram = Gram::Zero();
  Block block;
  int rows = 0;
  const auto flush = [&] {
    // The lower triangle as dot products of the block's columns (contiguous: SIMD pairs);
    // Eigen's rankUpdate packs a block this small for a general matrix kernel first. Two
    // loops, not one generic lambda over `block` and `block.topRows(rows)`: that form ran
    // 6 % slower (bench_compensator, the edge angle, 9.35 against 9.99 M events/s).
    if (rows == kBlockRows) {
      for (int j = 0; j < kBlockColumns; ++j) {
        for (int i = j; i < kBlockColumns; ++i) gram(i, j) += block.col(i).dot(block.col(j));
      }
    } else {
      for (int j = 0; j < kBlockColumns; ++j) {
        for (int i = j; i < kBlockColumns; ++i) gram(i, j) += block.col(i).head(rows).dot(block.col(j).head(rows));
      }
    }
    rows = 0;
  };
  CarrierRotor carrier(omega_rad_per_s);
  int n = 0;
  double first = 0.0;
  double last = 0.0;
  double widest_hole = 0.0;
  Solution out;
  std::size_t turn = 0;  // index of the first turnaround after the current point
  double applied = base_applied_rad_;
  int in_window = 0;
  for (const Point& p : points_) {
    if (p.time_s < start) continue;
    if (p.time_s > end) break;
    // Coverage is judged on every crossing, the fit takes every stride-th.
    if (in_window == 0) {
      first = p.time_s;
    } else {
      widest_hole = std::max(widest_hole, p.time_s - last);
    }
    last = p.time_s;
    if (in_window++ % stride != 0) continue;
    while (turn < turns_.size() && turns_[turn].time_s < p.time_s) applied = turns_[turn++].applied_sum_rad;
    if (n == 0) {
      out.psi_ref_rad = p.psi_rad;
      out.applied_ref_rad = applied;
    }
    ++n;
    const double u = p.time_s - centre_s;
    carrier.advance(u);
    auto r = block.row(rows);
    fill_row(r, u * inv_half, carrier.sin(), carrier.cos(), envelope);
    // The lock-in's phase steps at the two turnarounds: c₀ is the level between them, the
    // one a pick-off at the dither's zero would read.
    r[kN - 2] = p.time_s < w.turn_before_s ? -1.0 : 0.0;
    r[kN - 1] = p.time_s > w.turn_after_s ? 1.0 : 0.0;
    r[kPsiColumn] = p.psi_rad - out.psi_ref_rad;
    r[kAppliedColumn] = applied - out.applied_ref_rad;
    if (++rows == kBlockRows) flush();
  }
  if (rows > 0) flush();
  // The lower triangle holds the sums: the right-hand sides are the last two rows.
  const Matrix ata = gram.topLeftCorner<kN, kN>();
  const Vector aty = gram.block<1, kN>(kPsiColumn, 0).transpose();
  const Vector ats = gram.block<1, kN>(kAppliedColumn, 0).transpose();
  const bool covered = n >= kPointsPerUnknown * kN && first - start < kEndSlack * half_s &&
                       end - last < kEndSlack * half_s && widest_hole < kMaxHole * half_s;
  if (!covered) return std::nullopt;
  out.points = in_window;
  const Eigen::LLT<Matrix> llt(ata);
  if (llt.info() != Eigen::Success) return std::nullopt;
  out.psi = llt.solve(aty);
  out.applied = llt.solve(ats);
  return out;
}

double DitherStripper::dither_zero_offset_s(const Vector& sol, double half_s, double omega_rad_per_s,
                                            const Envelope* envelope) {
  // Newton on D(u) = Σ p_j x^j sin ωu + Σ q_j x^j cos ωu from u = 0 (the zero is µs away).
  double u = 0.0;
  for (int it = 0; it < kZeroIterations; ++it) {
    const double h = 1e-3 * half_s;
    const auto dither = [&](double uu) {
      const Vector r = row_at(uu, 1.0 / half_s, omega_rad_per_s, envelope);
      return r.dot(sol) - sol[0] - sol[1] * r[1];  // the step columns are zero in r
    };
    const double d = dither(u);
    const double slope = (dither(u + h) - dither(u - h)) / (2.0 * h);
    if (!(std::abs(slope) > 0.0)) return 0.0;
    u -= d / slope;
  }
  return u;
}

void DitherStripper::fit(const Window& w) {
  // The half cycle's midpoint is only near the dither's zero (the two turnarounds of a
  // changing amplitude sit asymmetrically, µs off): the fit is centred again on the zero
  // each pass finds, where the quadrature parts it does not model are smallest, and the
  // third harmonic then follows the amplitude the pass before found.
  double centre = w.centre_s;
  const int stride = std::max(1, last_window_points_ / kCentringPoints);
  std::optional<Solution> s = solve_at(w, centre, nullptr, stride);
  std::optional<Envelope> envelope;
  for (int pass = 1; s && pass < kPasses; ++pass) {
    const double u0 = dither_zero_offset_s(s->psi, w.half_s, w.omega_rad_per_s, envelope ? &*envelope : nullptr);
    if (!(std::abs(centre + u0 - w.centre_s) < kMaxRecentre * w.half_s) || s->psi[kAmplitude] == 0.0) {
      s.reset();
      break;
    }
    Envelope next;
    next.x_shift = u0 / w.half_s;
    for (int j = 0; j <= kAmplitudeDegree; ++j) next.amplitude[static_cast<std::size_t>(j)] = s->psi[kAmplitude + j];
    envelope = next;
    centre += u0;
    s = solve_at(w, centre, &*envelope, pass + 1 < kPasses ? stride : 1);
  }
  if (!s) {
    ++dropped_;
    return;
  }
  last_window_points_ = s->points;
  const double c0_psi = s->psi[0] + s->psi_ref_rad;
  const double c0_applied = s->applied[0] + s->applied_ref_rad;
  out_.push_back(AngleSample{gyro_, centre, c0_psi, c0_psi - c0_applied, after_reset_, segment_});
  after_reset_ = false;
  ++fitted_;
}

void DitherStripper::take(std::vector<AngleSample>& out) {
  out.insert(out.end(), out_.begin(), out_.end());
  out_.clear();
}

}  // namespace rlgc
