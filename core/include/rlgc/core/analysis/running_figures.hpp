// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The summary figures of a session, accumulated as its results arrive, in memory that does
// not grow with the session: the Allan deviation of the dither-free angle (its phase in a
// PhaseStore, e.g. a spill file) and the comparison with the simulator's truth. The batch
// functions of session_summary.hpp are these run once over whole vectors, so a session's
// figures are the batch figures of everything it saw, bit for bit.
#include <cstddef>
#include <deque>
#include <memory>
#include <vector>

#include "rlgc/core/analysis/allan_stream.hpp"
#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/truth_stats.hpp"

namespace rlgc {

/// Dither-free angle samples → the phase an Allan deviation reads. The pick-offs are not
/// evenly spaced (rising and falling dither zero crossings alternate), so the rate over each
/// interval kept — none across a reset, none starting before start_s — is what is summed:
/// u_{i+1} = u_i + Δθ_i/Δt_i, the phase in units of τ0 (x = τ0·u, τ0 the mean interval).
/// Summing the rate and not τ0 times it keeps the series independent of τ0, which is known
/// only at the end; the deviations of x at τ = m·τ0 are those of u at τ = m
/// (curve_of_rate_sums).
///
/// Where intervals are left out, the series resumes only at a sample an even number of
/// intervals after the last one it took. The two directions' samples sit apart by a constant
/// (hysteresis, a comparator's offset, the pick-off comparator's own: ψ alternates ±a
/// sample to sample), so a gap of odd length would drop one +2a or −2a with the interval and
/// leave a step of that size in the phase for good; a card that loses an edge now and then
/// would add a random walk of its own. The length is counted in mean intervals; where it is
/// not within kParityTolerance of a whole number, the series resumes at once, as before.
class AnglePhase {
 public:
  AnglePhase(double k_fringes_per_rad, bool compensated, PhaseStore& out);
  void add(const AngleSample& s);
  /// Leaves out every interval that starts before `start_s`; if some were taken already,
  /// the series starts again (the store is cleared): the figures never mix in a phase that
  /// a later start excludes.
  void set_start(double start_s);
  [[nodiscard]] double start_s() const { return start_s_; }
  [[nodiscard]] std::size_t intervals() const { return intervals_; }
  [[nodiscard]] double tau0_s() const;
  /// True once set_start() cleared the store (the caller resets its Allan sums); cleared by reading.
  [[nodiscard]] bool take_restart();

  /// Fewer rate intervals than this give no Allan curve.
  static constexpr std::size_t kMinIntervals = 8;
  /// How far from a whole number of mean intervals a gap may be and still have its parity read.
  static constexpr double kParityTolerance = 0.25;
  /// Intervals the series left out at gaps to resume on the last sample's direction.
  [[nodiscard]] std::size_t parity_skips() const { return parity_skips_; }

 private:
  /// May the series resume with the interval that starts at `from`, after a gap?
  [[nodiscard]] bool resumes_at(const AngleSample& from) const;

  double to_angle_;
  bool compensated_;
  PhaseStore& out_;
  double start_s_ = 0.0;
  bool have_previous_ = false;
  AngleSample previous_;
  double rate_sum_rad_per_s_ = 0.0;
  double dt_sum_s_ = 0.0;
  std::size_t intervals_ = 0;
  double first_taken_s_ = 0.0;  ///< start of the first interval taken
  double last_end_s_ = 0.0;      ///< end of the last interval taken
  bool contiguous_ = false;      ///< previous_ ends the last interval taken
  std::size_t parity_skips_ = 0;
  bool restarted_ = false;
};

/// A curve computed over rate sums u with τ0 = 1, relabelled for the true τ0 (τ, TDEV).
std::vector<AllanPoint> curve_of_rate_sums(std::vector<AllanPoint> curve, double tau0_s);

/// The octave Allan curve and noise terms of a growing angle series (allan_of_angles,
/// streamed).
class AngleAllan {
 public:
  AngleAllan(double k_fringes_per_rad, bool compensated, std::unique_ptr<PhaseStore> store);
  void add(const AngleSample& s) { phase_.add(s); }
  void set_start(double start_s) { phase_.set_start(start_s); }
  /// Brings the sums up to date (cost: the samples since the last update × octaves, plus at
  /// most `catch_up_limit` samples for an octave that joined late: see StreamingAllan).
  void update(std::size_t catch_up_limit = StreamingAllan::kNoLimit);
  /// update(limit), then the curve and its noise terms (empty with fewer than 8 intervals);
  /// with a limit, an octave still catching up is left out.
  [[nodiscard]] AllanResult result(std::size_t catch_up_limit = StreamingAllan::kNoLimit);
  [[nodiscard]] std::size_t pending() const { return store_->size() - allan_.samples(); }
  [[nodiscard]] std::size_t resident_bytes() const { return store_->resident_bytes(); }

 private:
  std::unique_ptr<PhaseStore> store_;
  AnglePhase phase_;
  StreamingAllan allan_;
};

/// The correlation of two series, one pair at a time (co-moments, Welford).
class RunningCorrelation {
 public:
  void add(double a, double b);
  /// 0 with fewer than 2 pairs or a constant series.
  [[nodiscard]] double value() const;

 private:
  std::size_t n_ = 0;
  double mean_a_ = 0.0, mean_b_ = 0.0, m2_a_ = 0.0, m2_b_ = 0.0, c_ab_ = 0.0;
};

/// compare_with_truth, streamed: the compensator's records and the simulator's true
/// turnarounds arrive in time order, each true turnaround is matched as soon as every
/// record that could match it has come.
class TruthMatcher {
 public:
  TruthMatcher(double k_fringes_per_rad, double dither_freq_hz);
  void add_turns(std::span<const TurnaroundRecord> turns);
  void add_truth(std::span<const TurnaroundTruth> truth);
  /// Matches what is still waiting (at the end: no more records will come).
  void finish();
  [[nodiscard]] TruthComparison result() const;
  /// Records and truths waiting to be matched (bounded: a few dither cycles' worth).
  [[nodiscard]] std::size_t waiting() const { return turns_.size() + truth_.size(); }

  /// Records further than this behind the newest are never waited on by a true turnaround
  /// (the simulator hands truth on with the events; this only bounds a truthless stream).
  static constexpr double kMatchHorizon_s = 10.0;

 private:
  struct Turn {
    double time_s;
    double applied_step_rad;
    bool estimated;
  };
  void match(bool all);
  void take(const TurnaroundTruth& t, const Turn* found);
  void restart_steady();

  double k_;
  double dither_freq_hz_;
  double tolerance_s_;
  std::deque<Turn> turns_;
  std::deque<TurnaroundTruth> truth_;
  double newest_turn_s_ = 0.0;
  bool any_turn_ = false;
  double learning_end_s_ = 0.0;
  // The figures, over the true turnarounds after the learning phase.
  std::size_t truth_turnarounds_ = 0;
  std::size_t matched_ = 0;
  std::size_t learning_ = 0;
  std::size_t steady_taken_ = 0;
  IncrementWalk raw_;
  IncrementWalk residual_;
  RunningCorrelation corr_;
  double sxy_ = 0.0;
  double sxx_ = 0.0;
};

}  // namespace rlgc
