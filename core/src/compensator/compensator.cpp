// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/compensator.hpp"

#include <stdexcept>

namespace rlgc {

Compensator::Compensator(const ChannelMap& channels, CardClock clock,
                         std::vector<GyroCompensatorConfig> configs)
    : channels_(channels), clock_(clock) {
  if (configs.size() != channels.gyro_count()) {
    throw std::invalid_argument("one compensator configuration per gyro is needed");
  }
  gyros_.reserve(configs.size());
  for (std::size_t g = 0; g < configs.size(); ++g) {
    GyroCompensatorConfig c = configs[g];
    c.angle_source = resolve_angle_source(c.angle_source, channels.gyros()[g].pickoff.has_value());
    if (c.pickoff_smoothing.tick_s <= 0.0) c.pickoff_smoothing.tick_s = clock.tick_s();
    gyros_.emplace_back(g, c);
  }
  routes_.resize(channels.channel_count() + 1);
  for (std::size_t ch = 0; ch < routes_.size(); ++ch) {
    if (const auto r = channels.route(static_cast<ChannelId>(ch))) {
      routes_[ch] = Route{static_cast<std::uint16_t>(r->gyro), r->role, true};
    }
  }
}

void Compensator::process(const EventBlock& block) {
  std::size_t next_gap = 0;
  const double inv_rate = 1.0 / clock_.rate_hz;
  for (const CrossingEvent& e : block.events) {
    // Gaps are card-wide: every gyro forgets its state at the first event after one.
    while (next_gap < block.gaps.size() && block.gaps[next_gap].to_tick <= e.tick) {
      for (auto& g : gyros_) g.on_gap();
      ++next_gap;
    }
    const Route route = e.channel < routes_.size() ? routes_[e.channel] : Route{};
    if (!route.mapped) {
      ++unmapped_;
      continue;
    }
    gyros_[route.gyro].on_edge(static_cast<double>(e.tick) * inv_rate, route.role, e.edge);
  }
  for (; next_gap < block.gaps.size(); ++next_gap) {
    for (auto& g : gyros_) g.on_gap();
  }
}

void Compensator::take(std::vector<TurnaroundRecord>& turns, std::vector<AngleSample>& angles) {
  for (auto& g : gyros_) g.take(turns, angles);
}

}  // namespace rlgc
