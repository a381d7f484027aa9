// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The live lock-in compensator of one gyro: edges in, turnarounds and dither-free angle out.
//
//   edges → quadrature decoder → crossings (ring buffer) → turnaround detection (reversals,
//   chatter merged) → step estimate (paper | joint | model) → compensated phase
//
// Work per edge is O(1) amortised (a fit of ≤ 2·(skip+fit) crossings per turnaround, one
// turnaround per ≈ 470 edges at 28 cm); memory is a fixed ring of recent crossings. The
// correction of a turnaround is known `skip + fit` crossings after it (docs/compensator.md).
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/compensator/angle_sample.hpp"
#include "rlgc/core/compensator/chatter_filter.hpp"
#include "rlgc/core/compensator/crossing.hpp"
#include "rlgc/core/compensator/dither_meter.hpp"
#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/edge_lane.hpp"
#include "rlgc/core/compensator/level_pattern.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/compensator/pickoff_smoother.hpp"
#include "rlgc/core/compensator/step_corrector.hpp"
#include "rlgc/core/compensator/window_sink.hpp"
#include "rlgc/core/defaults.hpp"
#include "rlgc/core/quadrature_decoder.hpp"

namespace rlgc {

/// Where the dither-free angle comes from.
enum class AngleSource : std::uint8_t {
  automatic,  ///< the edges (see resolve_angle_source for why, measured)
  pickoff,    ///< the beat phase at the pick-off's zero crossings
  edges,      ///< a fit of the dither motion to the beat's crossings (DitherStripper)
};

std::string_view to_string(AngleSource source);
/// "auto", "pickoff", "edges"; nullopt for anything else.
std::optional<AngleSource> parse_angle_source(std::string_view name);
/// `automatic` made concrete: the edges, whatever the card and whether a pick-off is wired
/// (a wired pick-off still teaches the level pattern). A
/// pick-off sample is ψ at the stamped zero crossing of the dither, where the beat runs at its
/// peak rate, so it carries the stamp's rounding times that rate (10 ns × ≈ 1e6 rad/s on a 100
/// MHz card): a white-angle noise larger than the random walk at short τ and, wherever the
/// dither period sits near a ratio of small whole numbers of ticks, a patterned one that the
/// Allan curve's noise terms read as random walk. Measured over 24 gyros drawn at random
/// (docs/angle-source-study.md, 20 s each): on 100 MHz cards the pick-off's compensated Allan
/// ARW lay 0.78–1.19 of its truth (2 of 13 within ±5 %), the edges' 0.98–1.03 (13 of 13); on
/// 50 and 20 MHz cards 0.29–18 against 0.95–1.01.
inline AngleSource resolve_angle_source(AngleSource source) {
  return source == AngleSource::automatic ? AngleSource::edges : source;
}

struct GyroCompensatorConfig {
  EstimatorSettings estimator;
  double k_fringes_per_rad = 85155.0;  ///< the gyro's scale factor (from geometry or profile)
  double dither_freq_hz = defaults::kDitherFreq_hz;  ///< nominal, for merging chatter and sanity checks
  DecodeMode mode = DecodeMode::quadrature;
  /// Crossings per side a window sink is given (0: the estimator's own window). A larger
  /// value only makes turnarounds close later; the estimates are unchanged.
  int capture_crossings = 0;
  std::optional<LockinPrior> lockin_prior;
  /// The multi-gyro Compensator resolves `automatic` from the channel map.
  AngleSource angle_source = AngleSource::automatic;
  /// The pick-off angle's crossing times fitted over neighbouring periods (the Compensator
  /// fills in the card's tick).
  PickoffSmoothing pickoff_smoothing;
};

/// One turnaround as the compensator saw it.
struct TurnaroundRecord {
  std::size_t gyro = 0;
  double time_s = 0.0;               ///< t_ref: between the last crossing before and the first after
  bool phase_minimum = false;        ///< ψ turned from decreasing to increasing
  double vertex_phase_rad = 0.0;
  double curvature_rad_per_s2 = 0.0;
  double fit_step_rad = 0.0;         ///< what the estimator's fit measured (paper or joint)
  /// The fit's own 1σ of its step (from its residuals); NaN when the fit cannot tell.
  double fit_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  double applied_step_rad = 0.0;     ///< what was subtracted (0 when no estimate was possible)
  bool estimated = false;
  /// model only: Ω_L and β were still being learned (the joint estimate was applied).
  bool learning = false;
  /// model only: how far its prediction was trusted, and its weight in the applied step
  /// (1: the prediction alone; NaN while learning or for other estimators).
  ModelHealth model_health = ModelHealth::not_used;
  double model_weight = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t reversals = 1;       ///< > 1: chatter was merged into this turnaround
  double known_at_s = 0.0;           ///< when the correction was known (the closing crossing)

  /// What the estimator decided for this turnaround (the compensator's and calibration's).
  void set_correction(const StepCorrection& c) {
    applied_step_rad = c.applied_step_rad;
    model_health = c.health;
    model_weight = c.model_weight;
    learning = c.health == ModelHealth::learning;
  }
};

struct CompensatorCounters {
  std::uint64_t edges = 0;
  std::uint64_t turnarounds = 0;
  std::uint64_t estimated = 0;
  std::uint64_t chatter_merged = 0;    ///< extra reversals folded into turnarounds
  std::uint64_t chatter_passes = 0;    ///< reversal clusters with no net turn
  std::uint64_t chatter_folded = 0;    ///< crossings the chatter filter folded away (toggles at one level)
  std::uint64_t resets = 0;            ///< gaps and lost edges
};

class GyroCompensator {
 public:
  GyroCompensator(std::size_t gyro, const GyroCompensatorConfig& config);

  void on_edge(double time_s, SignalRole role, Edge edge);
  /// This gyro's edges in stream order: the same as on_edge(lane.time_s(i), role, edge) for
  /// each, with the plain crossings between turnarounds (most of them) taken a stretch at a
  /// time (QuadratureDecoder::Run::scan).
  void on_edges(const EdgeLane& lane);
  /// The stream lost data: forget everything that depends on continuity.
  void on_gap();
  /// The stream ended: emit the angle samples still held for their neighbours.
  void finish();
  /// Every window this compensator fits is shown to `sink` (nullptr: none).
  void set_window_sink(WindowSink* sink) { sink_ = sink; }

  /// Completed outputs since the last take (moved out).
  void take(std::vector<TurnaroundRecord>& turns, std::vector<AngleSample>& angles);

  /// A copy: the chatter filter keeps its own count.
  [[nodiscard]] CompensatorCounters counters() const {
    CompensatorCounters c = counters_;
    c.chatter_folded = chatter_.folded();
    return c;
  }
  [[nodiscard]] const QuadratureDecoder& decoder() const { return decoder_; }
  [[nodiscard]] const LockinModel& model() const { return corrector_.model(); }
  [[nodiscard]] const StepCorrector& corrector() const { return corrector_; }
  [[nodiscard]] const GyroCompensatorConfig& config() const { return config_; }
  /// The dither as measured from the turnarounds (its frequency is what the fit assumes).
  [[nodiscard]] const DitherMeter& dither() const { return dither_; }
  /// The source of this gyro's angle samples (never automatic here: pick-off unless edges).
  [[nodiscard]] AngleSource angle_source() const { return stripper_ ? AngleSource::edges : AngleSource::pickoff; }
  /// Half-cycle windows the edge angle fitted and dropped (0 with a pick-off angle).
  [[nodiscard]] std::uint64_t edge_angle_windows() const { return stripper_ ? stripper_->windows_fitted() : 0; }
  [[nodiscard]] std::uint64_t edge_angle_dropped() const { return stripper_ ? stripper_->windows_dropped() : 0; }
  /// The edge fits' feed and log (DitherStripper::use_fits); nothing without an edge angle.
  void use_edge_fits(EdgeFitFeed* feed, EdgeFitLog* log) {
    if (stripper_) stripper_->use_fits(feed, log);
  }
  [[nodiscard]] std::uint64_t edge_fits_from_feed() const { return stripper_ ? stripper_->windows_from_feed() : 0; }
  [[nodiscard]] std::optional<double> edge_feed_ended_s() const {
    return stripper_ ? stripper_->feed_ended_s() : std::nullopt;
  }
  /// Pick-off angle samples whose time the neighbouring periods' fit set, and those kept as stamped.
  [[nodiscard]] const PickoffSmoother& pickoff_smoother() const { return smoother_; }
  /// Where the comparators switch within a fringe, as learned around the pick-offs.
  [[nodiscard]] const LevelPattern& level_pattern() const { return pattern_; }

 private:
  static constexpr std::size_t kRing = 512;
  /// Most crossings a turnaround fit may look at on one side.
  static constexpr std::size_t kMaxWindow = 128;

  /// Crossings per side each turnaround waits for and is given (fixed by the configuration;
  /// kept, not recomputed: on_crossing asks at every crossing).
  [[nodiscard]] int window() const { return window_crossings_; }

  [[nodiscard]] const Crossing& at(std::uint64_t index) const { return ring_[index % kRing]; }
  /// Crossings first … first + n − 1 (n ≤ kMaxWindow) in order: in the ring, or copied to `scratch`.
  [[nodiscard]] std::span<const Crossing> ring_span(std::uint64_t first, std::uint64_t n, Crossing* scratch) const;
  /// A crossing of chattering comparators, through the chatter filter (kept out of line:
  /// clean comparators never take this path).
  [[gnu::noinline]] void filter(const Crossing& c);
  /// A crossing the chatter filter let through (or bypassed).
  void accept(const Crossing& c, bool reversal);
  void on_crossing(const Crossing& c, bool reversal);
  /// From lane[i]: the plain crossings on_edge() would only decode and store, taken as one
  /// stretch; returns the index of the first edge on_edge() must see.
  std::size_t take_plain_crossings(const EdgeLane& lane, std::size_t i);
  void close_cluster();
  void estimate(std::uint64_t last_before, std::uint64_t first_after, std::uint32_t reversals);
  /// The pick-offs whose crossings are in: each waits for LevelPattern::kSideCrossings after
  /// it (`final`: the stream broke or ended, each takes what there is).
  void resolve_pickoffs(bool final = false);
  void reset();

  std::size_t gyro_;
  GyroCompensatorConfig config_;
  QuadratureDecoder decoder_;
  ChatterFilter chatter_;
  bool chattering_ = false;  // a run of three at one level was seen: filter from now on
  StepCorrector corrector_;
  DitherMeter dither_;
  std::optional<DitherStripper> stripper_;  // engaged when the angle comes from the edges
  CompensatorCounters counters_;  // all but chatter_folded, which the filter counts

  std::vector<Crossing> ring_;
  std::vector<Crossing> scratch_;  // a window's two sides where they wrap round the ring's end
  int window_crossings_ = 0;
  std::uint64_t count_ = 0;  // crossings seen since the last reset

  // Open cluster of reversals (a turnaround, possibly with chatter).
  bool cluster_open_ = false;
  std::uint64_t cluster_last_before_ = 0;  // index of the last crossing before it
  std::uint64_t cluster_first_after_ = 0;  // index of the last reversal edge
  std::uint32_t cluster_reversals_ = 0;
  // Crossings before this index belong to the previous turnaround's region.
  std::uint64_t region_start_ = 0;

  double applied_sum_rad_ = 0.0;
  std::vector<std::pair<double, double>> applied_;  // (t_ref, running sum) of recent turns
  /// A pick-off waiting for the crossings after it; `crossings_before` is count_ when it came
  /// (with clean comparators, the index of the first crossing after it).
  struct PendingPickoff {
    double time_s = 0.0;
    std::uint64_t crossings_before = 0;
  };
  std::vector<PendingPickoff> pending_pickoffs_;
  PickoffSmoother smoother_;
  LevelPattern pattern_;
  bool reset_pending_ = true;

  std::vector<TurnaroundRecord> out_turns_;
  std::vector<AngleSample> out_angles_;
  WindowSink* sink_ = nullptr;
};

}  // namespace rlgc
