// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The compensator for a whole card: routes each event to its gyro's GyroCompensator (the
// gyros are independent), and resets every gyro across a stream gap. With threads, one
// pass sorts a block into the gyros' lanes and the gyros then run side by side, each on its
// own edges in order with the gaps where they fell (a gyro's output does not depend on how
// its edges are sliced, so the results are the same).
#include <memory>
#include <span>
#include <vector>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/compensator/gyro_workers.hpp"
#include "rlgc/core/event_block.hpp"

namespace rlgc {

class Compensator {
 public:
  /// One config per gyro of the channel map.
  Compensator(const ChannelMap& channels, CardClock clock, std::vector<GyroCompensatorConfig> configs);

  void process(const EventBlock& block);
  /// The stream ended: every gyro emits what it holds (take() after this).
  void finish() {
    for (GyroCompensator& g : gyros_) g.finish();
  }
  void take(std::vector<TurnaroundRecord>& turns, std::vector<AngleSample>& angles);
  /// Every gyro's windows go to `sink` (nullptr: none).
  void set_window_sink(WindowSink* sink) {
    for (GyroCompensator& g : gyros_) g.set_window_sink(sink);
    shared_sink_ = sink != nullptr;
  }
  /// Threads for the gyros (the caller's included; at most one per gyro). 1, the default,
  /// runs them in turn. A window sink is shared by the gyros, so with one set they run in
  /// turn whatever this says.
  void set_threads(unsigned threads);
  [[nodiscard]] unsigned threads() const { return workers_ ? workers_->threads() : 1U; }

  /// Gyro i's edge fits from `feed` and/or into `log` (GyroCompensator::use_edge_fits); each
  /// gyro's are used only on the thread that runs it.
  void use_edge_fits(std::size_t gyro, EdgeFitFeed* feed, EdgeFitLog* log) { gyros_.at(gyro).use_edge_fits(feed, log); }
  [[nodiscard]] std::size_t gyro_count() const { return gyros_.size(); }
  [[nodiscard]] const GyroCompensator& gyro(std::size_t i) const { return gyros_[i]; }
  [[nodiscard]] std::uint64_t unmapped_events() const { return unmapped_; }
  /// The events each gyro was handed so far (its lanes' lengths, counted once per slice
  /// rather than once per event: the session's own count per event was 4 % of a replay).
  [[nodiscard]] const std::vector<std::uint64_t>& gyro_events() const { return gyro_events_; }

 private:
  /// Per channel id: the gyro and the role's part of the edge code, packed so the per-event
  /// lookup is one small load.
  struct Route {
    std::uint16_t gyro = 0;
    EdgeCode role_code = 0;  ///< edge_code(role, falling): the edge's bit is or-ed in
    bool mapped = false;
  };

  /// One stretch of the stream without a gap: each gyro's edges into its lane, then to it.
  void dispatch(std::span<const CrossingEvent> events);
  /// The gyros' edges into their lanes; the lanes' starts are written to ticks/codes and
  /// their sizes counted up in `sizes` (zeroed by the caller). Inlined into dispatch, so
  /// arrays local to it stay out of reach of the byte-wide stores. OneGyro: every mapped
  /// event is gyro 0's.
  /// Each gyro its lane's first sizes[g] edges.
  void hand_over(const std::size_t* sizes);
  template <bool OneGyro>
  [[gnu::always_inline]] inline void scatter(std::span<const CrossingEvent> events, Tick** ticks, EdgeCode** codes,
                                             std::size_t* sizes);
  /// The block with its gyros side by side (workers_).
  void process_in_parallel(const EventBlock& block);

  ChannelMap channels_;
  CardClock clock_;
  std::vector<Route> routes_;
  std::vector<GyroCompensator> gyros_;
  // Per gyro, kept between blocks: room for the ticks and codes of its edges (EdgeLane).
  std::vector<std::vector<Tick>> lane_ticks_;
  std::vector<std::vector<EdgeCode>> lane_codes_;
  std::uint64_t unmapped_ = 0;
  std::vector<std::uint64_t> gyro_events_;
  std::unique_ptr<GyroWorkers> workers_;
  bool shared_sink_ = false;
  // The parallel path: per gyro, its lane's size and where in it each of the block's gaps falls.
  std::vector<std::size_t> lane_sizes_;
  std::vector<std::vector<std::size_t>> gap_at_;
};

}  // namespace rlgc
