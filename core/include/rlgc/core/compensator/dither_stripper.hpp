// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The dither-free angle from the beat's own crossings, for benches that wire no dither
// pick-off (docs/compensator.md, "The angle without a pick-off").
//
// Between two turnarounds the beat phase is the input angle plus the dither angle:
//   ψ(t) = c₀ + c₁·x + Σ_{j≤J} p_j·x^j·sin ωu + Σ_{j≤1} q_j·x^j·cos ωu,  u = t − t_c, x = u/h,
// with t_c the midpoint of the half cycle (where the dither angle crosses zero), h half a
// dither period and ω the dither's frequency from its zeros' own spacing (the measured one
// until two windows give it: fit()). The dither is a carrier whose amplitude
// a polynomial of degree J follows over one period (a high-Q resonator's amplitude moves
// smoothly), with a linear quadrature part (the angle of a rate A(t)·sin ωt has A'/ω in
// quadrature; a slow phase drift too); the input angle moves linearly. c₀ is then the
// dither-free phase at t_c, one sample per half cycle, the pick-off's rate. A stiffening
// flexure adds a third harmonic in phase, Σ_{j≤2} r_j·x^j·sin 3ωu; the lock-in's phase steps at the two
// turnarounds are unknowns too, so that c₀ is the level between them, the one a pick-off
// at the dither's zero reads.
//
// What the model leaves out, and why: x²·cos ωu together with cos ωu and the odd powers of
// sin ωu nearly reproduces a constant over one period, so the fit could no longer tell c₀
// from the dither — the variance of c₀ grows 10⁵-fold (N·(AᵀA)⁻¹₀₀ for the crossings of one
// period: 4.2 with a linear quadrature part, 4·10⁵ with a cubic one); cos 3ωu (a third
// harmonic out of phase) raises it 4-fold, a second harmonic 60-fold (docs/compensator.md). The compensated sample fits the same model to ψ − S(t), S the
// running sum of the steps applied at the turnarounds: S is constant between turnarounds, so
// its c₀ is Σ_r w_r·(S_r − S_0) + S_0 over the window's runs, the weights from the
// crossings alone (edge_fit.hpp: a replay takes them from the cache of an earlier one).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "rlgc/core/compensator/angle_sample.hpp"
#include "rlgc/core/compensator/carrier_moments.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc {

class DitherStripper {
 public:
  /// Degree of the amplitude's polynomial (3: one cubic piece of the dither's amplitude).
  static constexpr int kAmplitudeDegree = 3;
  /// Degree of the quadrature part's polynomial (see above).
  static constexpr int kQuadratureDegree = 1;
  /// Degree of the third harmonic's amplitude polynomial.
  static constexpr int kHarmonicDegree = 2;
  /// Unknowns of the fit: c₀, c₁, the three envelopes' coefficients and the phase steps at
  /// the window's two turnarounds.
  static constexpr int kUnknowns =
      2 + (kAmplitudeDegree + 1) + (kQuadratureDegree + 1) + (kHarmonicDegree + 1) + 2;

  explicit DitherStripper(std::size_t gyro) : gyro_(gyro) {}

  void on_crossing(double time_s, double psi_rad);
  /// A stretch of crossings with no turnaround among them, at ticks[k]·tick_s with level
  /// first_level + k·direction (ψ = level·step_rad): what on_crossing of each gives, without a
  /// call and a test of the pending windows per crossing.
  void on_crossings(std::span<const Tick> ticks, double tick_s, std::int64_t first_level, int direction,
                    double step_rad);
  /// A turnaround at time_s; applied_sum_rad is the sum of the steps applied up to and
  /// including it; the window between it and the previous one is fitted once the crossings
  /// half a period past it are in. dither_freq_hz 0: not measured yet, the window waits for
  /// the first turnaround that brings it.
  void on_turnaround(double time_s, double applied_sum_rad, double dither_freq_hz);
  /// Continuity broke (a gap or a lost edge): everything pending is dropped.
  void on_reset(std::uint64_t segment);

  /// Samples completed since the last take (appended, then forgotten here).
  void take(std::vector<AngleSample>& out);

  [[nodiscard]] std::uint64_t windows_fitted() const { return fitted_; }
  [[nodiscard]] std::uint64_t windows_dropped() const { return dropped_; }
  /// Fits made, the centring passes' and the samples' (a replay's fits from the feed make none).
  [[nodiscard]] std::uint64_t fit_passes() const { return passes_; }

  /// Earlier fits of these crossings to take instead of fitting (a replay's cache), and/or a
  /// log of every window's fit (to make one). A record is taken only for the very window it
  /// was made for; from the first that is not, every window is fitted afresh.
  void use_fits(EdgeFitFeed* feed, EdgeFitLog* log) {
    feed_ = feed;
    log_ = log;
  }
  /// Windows whose fit came from the feed.
  [[nodiscard]] std::uint64_t windows_from_feed() const { return from_feed_; }
  /// Where the feed stopped matching or ran out (the window's midpoint; nullopt: it did not).
  [[nodiscard]] std::optional<double> feed_ended_s() const { return feed_ended_s_; }

  /// The fundamental's amplitude polynomial from an earlier pass, which the third harmonic
  /// then follows (a distortion in proportion to the motion).
  struct Envelope {
    double x_shift = 0.0;  // this pass's x = 0 in the earlier pass's x
    std::array<double, kAmplitudeDegree + 1> amplitude{};
    /// The polynomial in this pass's x, normalised to its value at the earlier pass's centre:
    /// A(x + x_shift)/A(0) = Σ_k g_k·x^k.
    [[nodiscard]] std::array<double, kAmplitudeDegree + 1> powers() const;
  };

 private:
  using Point = CarrierMoments::Crossing;
  /// The crossings kept, oldest first, in a ring that doubles when full: every crossing
  /// passes through it, and a deque's chunk allocations and two-level indexing were ≈ half of
  /// a replay's compensator time with the fits from the cache.
  class PointRing {
   public:
    [[nodiscard]] std::size_t size() const { return size_; }
    [[nodiscard]] bool empty() const { return size_ == 0; }
    [[nodiscard]] const Point& operator[](std::size_t i) const { return buf_[(head_ + i) & mask_]; }
    [[nodiscard]] const Point& front() const { return (*this)[0]; }
    [[nodiscard]] const Point& back() const { return (*this)[size_ - 1]; }
    void push_back(const Point& p) {
      if (size_ == buf_.size()) grow(0);
      buf_[(head_ + size_) & mask_] = p;
      ++size_;
    }
    void pop_front() { drop_front(1); }
    void drop_front(std::size_t n) {
      head_ = (head_ + n) & mask_;
      size_ -= n;
    }
    void clear() { head_ = size_ = 0; }
    /// Room for `n` crossings in all, so that append_until writes without a test for growth.
    void reserve(std::size_t n) {
      if (buf_.size() < n) grow(n);
    }
    /// The crossings ticks[from…] (at ticks·tick_s, ψ = level·step_rad, the level from
    /// `level` at `from` on by `direction`) up to and including the first later than due_s,
    /// the oldest let go to hold at most max_size; returns the index past the last one kept.
    /// Needs room for min(size() + the crossings, max_size) (reserve): the loop keeps the
    /// ring's state in registers, where a push_back per crossing stored it back each time
    /// (on_crossings 12 → 6 % of a replay's profile with every fit from the cache).
    std::size_t append_until(std::span<const Tick> ticks, std::size_t from, double tick_s, std::int64_t level,
                             int direction, double step_rad, double due_s, std::size_t max_size);
    /// The first crossing at or after time_s (size(): none), by bisection: the crossings come in
    /// time order (a lane's edges are the card's stamps in order).
    [[nodiscard]] std::size_t first_not_before(double time_s) const {
      return first_failing(0, [time_s](double t) { return t < time_s; });
    }
    /// The first crossing from `from` on later than time_s (size(): none).
    [[nodiscard]] std::size_t first_after(double time_s, std::size_t from) const {
      return first_failing(from, [time_s](double t) { return !(t > time_s); });
    }
    /// The widest interval between consecutive crossings of [from, to) (from < to).
    [[nodiscard]] double widest_gap_s(std::size_t from, std::size_t to) const;
    /// The crossings as two contiguous stretches, oldest first (a loop over them runs as over
    /// an array: indexing through the mask cost the fit 6 %).
    [[nodiscard]] std::array<std::span<const Point>, 2> spans() const {
      const std::size_t first = std::min(size_, buf_.size() - head_);
      return {std::span<const Point>(buf_.data() + head_, first), std::span<const Point>(buf_.data(), size_ - first)};
    }

   private:
    /// The first crossing from `from` on whose time fails `holds`, which holds for a prefix.
    /// (A bisection of its own: std::ranges::partition_point over an iota view does not
    /// compile with clang 14 and libstdc++ 12, the clang build's pair on Debian 12.)
    template <typename Holds>
    [[nodiscard]] std::size_t first_failing(std::size_t from, Holds holds) const {
      std::size_t lo = from;
      std::size_t hi = std::max(from, size_);
      while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (holds((*this)[mid].time_s)) {
          lo = mid + 1;
        } else {
          hi = mid;
        }
      }
      return lo;
    }
    /// Doubled (from 4 096) until it holds at_least, the crossings copied once.
    void grow(std::size_t at_least);
    std::vector<Point> buf_;
    std::size_t mask_ = 0;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
  };
  struct Turn {
    double time_s;
    double applied_sum_rad;  // after this turnaround's step
  };
  struct Window {
    double centre_s;
    double half_s;
    double omega_rad_per_s;
    double turn_before_s;  // the half cycle's turnarounds
    double turn_after_s;
  };

  using Vector = Eigen::Matrix<double, kUnknowns, 1>;
  struct Solution {
    Vector psi;  // the model's coefficients for ψ − psi_ref
    double psi_ref_rad = 0.0;
    double applied_ref_rad = 0.0;  // S_0
    int points = 0;  // crossings in the window (fitted or not)
    // c₀ of S: Σ_r run_weight[r]·(S_r − S_0) + S_0 (EdgeFit), for up to kMaxRuns runs.
    int runs = 0;
    std::array<std::int16_t, EdgeFit::kMaxRuns> run_turn{};
    std::array<double, EdgeFit::kMaxRuns> run_weight{};
    double c0_applied_rad = 0.0;  // beyond kMaxRuns runs: from the second right-hand side
    // The sample: the dither-free ψ − psi_ref at the fit's centre, or at the dither's zero
    // zero_offset_s from it (Pass::sample_at_zero), where c₀ of S is weighed too.
    double sample_rad = 0.0;
    double zero_offset_s = 0.0;
    bool at_zero = false;  // Pass::sample_at_zero found the zero close enough to sample there
  };
  /// What a fit is for: only ψ's coefficients (a centring pass, every stride-th crossing), the
  /// sample at the fit's centre, or the sample at the zero of the dither the fit finds.
  enum class Pass { centring, sample_here, sample_at_zero };

  void fit(const Window& w);
  /// Where the last window's zero places this one's (nullopt: no last window just before, or
  /// the prediction far off the midpoint; the first pass then centres on the midpoint).
  [[nodiscard]] std::optional<double> predicted_centre(const Window& w) const;
  /// The window fitted here (its record's outcome and weights); `c0_applied_rad` set when the
  /// record cannot carry it (EdgeFit::Outcome::refit).
  void fit_afresh(const Window& w, EdgeFit& f, double& c0_applied_rad);
  /// The feed's record for this window, or nullptr (then the feed is not read again).
  const EdgeFit* fit_from_feed(const EdgeFit& window, double centre_s);
  /// The applied sum in a record's run (EdgeFit::run_turn).
  [[nodiscard]] double applied_in(std::int16_t turn) const;
  [[nodiscard]] double c0_applied(const EdgeFit& f) const;
  /// The measured frequency into a window that waited for it; false: its turnarounds are no
  /// half cycle at that frequency.
  static bool take_frequency(Window& w, double dither_freq_hz);
  /// The model fitted to the crossings within ±half_s of centre_s (nullopt: too few, a hole).
  /// `stride`: every stride-th crossing is fitted (the centring passes thin them out).
  /// `pass`: a sample's pass also weighs the runs for c₀ of S (the centring passes need only
  /// ψ's fit: weighing them too cost the fit 6 %). Pass::sample_at_zero samples at the zero
  /// of the dither it fits, where that lies within kSampleAtZeroWithin·h of centre_s and the
  /// envelope needs no pass of its own (else at_zero is false: the caller fits again).
  [[nodiscard]] std::optional<Solution> solve_at(const Window& w, double centre_s, const Envelope* envelope,
                                                 int stride, Pass pass) const;
  /// Where the fitted dither angle crosses zero, relative to the fit's centre.
  static double dither_zero_offset_s(const Vector& sol, double half_s, double omega_rad_per_s,
                                     const Envelope* envelope);
  void trim();
  /// One crossing into the ones kept (at most kMaxPoints, the oldest let go).
  void keep(double time_s, double psi_rad);
  /// The time past which a crossing has the front pending window fitted (+∞: none is due).
  [[nodiscard]] double next_fit_after_s() const;
  void fit_due(double time_s);

  std::size_t gyro_;
  PointRing points_;
  std::deque<Turn> turns_;
  double base_applied_rad_ = 0.0;  // S before the oldest turn kept
  std::deque<Window> pending_;  // in time order; omega 0: waiting for the dither's frequency
  std::size_t awaiting_ = 0;    // … of which waiting
  std::vector<AngleSample> out_;
  std::uint64_t segment_ = 0;
  bool after_reset_ = true;
  std::uint64_t fitted_ = 0;
  std::uint64_t dropped_ = 0;
  int last_window_points_ = 0;  // crossings of the last window fitted
  std::uint64_t crossings_ = 0;  // received since construction
  EdgeFitFeed* feed_ = nullptr;
  EdgeFitLog* log_ = nullptr;
  std::uint64_t from_feed_ = 0;
  std::optional<double> feed_ended_s_;
  /// The last window fitted: its zero and its second turnaround (NaN: none since a reset).
  double last_zero_s_ = 0.0;
  double last_turn_after_s_ = std::numeric_limits<double>::quiet_NaN();
  /// The last window's EdgeFit::prediction_held: the next one is fitted once (fit_afresh).
  bool last_prediction_held_ = false;
  /// The spacing of consecutive zeros, followed (kZeroSpacingGain; NaN: none since a reset).
  double zero_spacing_s_ = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t passes_ = 0;
};

}  // namespace rlgc
