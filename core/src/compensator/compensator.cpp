// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/compensator.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace rlgc {
namespace {
/// Events handed to the gyros at a time: 4 096 × 9 B per lane (a tick and a code: 36 KB) stays in L2.
constexpr std::size_t kDispatchSlice = 4096;
/// Up to this many gyros the dispatch keeps its lanes' ends in local arrays.
constexpr std::size_t kLocalLanes = 8;
/// Blocks smaller than this run their gyros in turn: a live card's blocks of a few
/// milliseconds are not worth waking a helper for (a replay's chunks hold up to 65 536).
constexpr std::size_t kParallelMinEvents = 8192;

/// The end of the stretch before the next gap, from `pos`.
std::size_t stretch_end(std::span<const CrossingEvent> events, const EventBlock& block, std::size_t next_gap,
                        std::size_t pos) {
  if (next_gap >= block.gaps.size()) return events.size();
  const Tick to_tick = block.gaps[next_gap].to_tick;
  std::size_t end = pos;
  while (end < events.size() && events[end].tick < to_tick) ++end;
  return end;
}
}  // namespace

void Compensator::set_threads(unsigned threads) {
  const auto n = static_cast<unsigned>(std::min<std::size_t>(std::max(threads, 1U), gyros_.size()));
  workers_ = n > 1 ? std::make_unique<GyroWorkers>(n) : nullptr;
  gap_at_.assign(gyros_.size(), {});
}

Compensator::Compensator(const ChannelMap& channels, CardClock clock,
                         std::vector<GyroCompensatorConfig> configs)
    : channels_(channels), clock_(clock) {
  if (configs.size() != channels.gyro_count()) {
    throw std::invalid_argument("one compensator configuration per gyro is needed");
  }
  gyros_.reserve(configs.size());
  for (std::size_t g = 0; g < configs.size(); ++g) {
    GyroCompensatorConfig c = configs[g];
    c.angle_source = resolve_angle_source(c.angle_source);
    if (c.pickoff_smoothing.tick_s <= 0.0) c.pickoff_smoothing.tick_s = clock.tick_s();
    gyros_.emplace_back(g, c);
  }
  gyro_events_.assign(gyros_.size(), 0);
  lane_ticks_.assign(gyros_.size(), std::vector<Tick>(kDispatchSlice));
  lane_codes_.assign(gyros_.size(), std::vector<EdgeCode>(kDispatchSlice));
  routes_.resize(channels.channel_count() + 1);
  for (std::size_t ch = 0; ch < routes_.size(); ++ch) {
    if (const auto r = channels.route(static_cast<ChannelId>(ch))) {
      routes_[ch] = Route{static_cast<std::uint16_t>(r->gyro), edge_code(r->role, Edge::falling), true};
    }
  }
}

void Compensator::process(const EventBlock& block) {
  if (workers_ && !shared_sink_ && block.events.size() >= kParallelMinEvents) {
    process_in_parallel(block);
    return;
  }
  // Gaps are card-wide: every gyro forgets its state at the first event after one. Between
  // them, each gyro's edges go to it together (the gyros are independent; each gyro's own
  // order is the stream's).
  const std::span<const CrossingEvent> events(block.events);
  std::size_t pos = 0;
  for (std::size_t next_gap = 0;; ++next_gap) {
    const std::size_t end = stretch_end(events, block, next_gap, pos);
    // In slices, so each gyro's lane stays in cache however large the block.
    for (; pos < end; pos += std::min(end - pos, kDispatchSlice)) {
      dispatch(events.subspan(pos, std::min(end - pos, kDispatchSlice)));
    }
    if (next_gap >= block.gaps.size()) break;
    for (auto& g : gyros_) g.on_gap();
  }
}

void Compensator::process_in_parallel(const EventBlock& block) {
  // One pass sorts the whole block into the gyros' lanes and notes where each gap falls in
  // each lane; then each gyro takes its lane, in slices, on its own thread. A gyro's output
  // does not depend on how its edges are sliced (Compensator.BlockSizeDoesNotChangeTheOutput).
  const std::span<const CrossingEvent> events(block.events);
  for (std::size_t g = 0; g < gyros_.size(); ++g) {
    if (lane_ticks_[g].size() < events.size()) {
      lane_ticks_[g].resize(events.size());
      lane_codes_[g].resize(events.size());
    }
    gap_at_[g].clear();
  }
  std::vector<std::size_t>& sizes = lane_sizes_;
  sizes.assign(gyros_.size(), 0);
  std::vector<Tick*> ticks(gyros_.size());
  std::vector<EdgeCode*> codes(gyros_.size());
  std::size_t pos = 0;
  for (std::size_t next_gap = 0;; ++next_gap) {
    const std::size_t end = stretch_end(events, block, next_gap, pos);
    scatter<false>(events.subspan(pos, end - pos), ticks.data(), codes.data(), sizes.data());
    pos = end;
    if (next_gap >= block.gaps.size()) break;
    for (std::size_t g = 0; g < gyros_.size(); ++g) gap_at_[g].push_back(sizes[g]);
  }
  for (std::size_t g = 0; g < gyros_.size(); ++g) gyro_events_[g] += sizes[g];
  const double tick_s = 1.0 / clock_.rate_hz;
  workers_->run(gyros_.size(), [&](std::size_t g) {
    std::size_t at = 0;
    for (std::size_t k = 0; k <= gap_at_[g].size(); ++k) {
      const std::size_t upto = k < gap_at_[g].size() ? gap_at_[g][k] : sizes[g];
      while (at < upto) {
        const std::size_t n = std::min(upto - at, kDispatchSlice);
        gyros_[g].on_edges(EdgeLane{std::span<const Tick>(lane_ticks_[g].data() + at, n),
                                    std::span<const EdgeCode>(lane_codes_[g].data() + at, n), tick_s});
        at += n;
      }
      if (k < gap_at_[g].size()) gyros_[g].on_gap();
    }
  });
}

void Compensator::dispatch(std::span<const CrossingEvent> events) {
  // At most kDispatchSlice events: each lane has room for all of them.
  if (gyros_.size() <= kLocalLanes) {
    // The lanes' ends in local arrays, which the byte-wide code stores cannot alias (held in
    // the object's vectors, every event reloaded them: 153 against 161 M events/s for three
    // gyros, bench_compensator); for one gyro its end stays in a register.
    std::array<Tick*, kLocalLanes> ticks{};
    std::array<EdgeCode*, kLocalLanes> codes{};
    std::array<std::size_t, kLocalLanes> sizes{};
    if (gyros_.size() == 1) {
      scatter<true>(events, ticks.data(), codes.data(), sizes.data());
    } else {
      scatter<false>(events, ticks.data(), codes.data(), sizes.data());
    }
    hand_over(sizes.data());
  } else {
    std::vector<Tick*> ticks(gyros_.size());
    std::vector<EdgeCode*> codes(gyros_.size());
    std::vector<std::size_t> sizes(gyros_.size(), 0);
    scatter<false>(events, ticks.data(), codes.data(), sizes.data());
    hand_over(sizes.data());
  }
}

void Compensator::hand_over(const std::size_t* sizes) {
  const double tick_s = 1.0 / clock_.rate_hz;
  for (std::size_t g = 0; g < gyros_.size(); ++g) {
    gyro_events_[g] += sizes[g];
    gyros_[g].on_edges(EdgeLane{std::span<const Tick>(lane_ticks_[g].data(), sizes[g]),
                                std::span<const EdgeCode>(lane_codes_[g].data(), sizes[g]), tick_s});
  }
}

template <bool OneGyro>
void Compensator::scatter(std::span<const CrossingEvent> events, Tick** ticks, EdgeCode** codes,
                          std::size_t* sizes) {
  for (std::size_t g = 0; g < gyros_.size(); ++g) {
    ticks[g] = lane_ticks_[g].data();
    codes[g] = lane_codes_[g].data();
  }
  const std::span<const Route> routes(routes_);
  std::uint64_t unmapped = 0;
  for (const CrossingEvent& e : events) {
    const Route route = e.channel < routes.size() ? routes[e.channel] : Route{};
    if (!route.mapped) [[unlikely]] {
      ++unmapped;
      continue;
    }
    const std::size_t g = OneGyro ? 0 : route.gyro;  // a constant index: kept in a register
    const std::size_t n = sizes[g]++;
    ticks[g][n] = e.tick;
    codes[g][n] = static_cast<EdgeCode>(route.role_code | static_cast<EdgeCode>(e.edge));
  }
  unmapped_ += unmapped;
}

void Compensator::take(std::vector<TurnaroundRecord>& turns, std::vector<AngleSample>& angles) {
  for (auto& g : gyros_) g.take(turns, angles);
}

}  // namespace rlgc
