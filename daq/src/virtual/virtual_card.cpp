// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/virtual_card.hpp"

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>

#include <fmt/format.h>
#include <gsl/gsl_randist.h>

namespace rlgc::sim {
namespace {

/// Jitter is Gaussian truncated here, so an event can be overtaken only by events at most
/// twice this far away: the card holds back that much before releasing a block.
constexpr double kJitterTruncateSigma = 6.0;

/// Time order; events in the same tick keep the order in which they happened.
bool tick_order(const CrossingEvent& x, const CrossingEvent& y) { return x.tick < y.tick; }

}  // namespace

VirtualCard::VirtualCard(VirtualCardConfig config)
    : config_(std::move(config)), jitter_rng_(gsl_rng_alloc(gsl_rng_taus2)) {
  if (std::string why = validate(config_); !why.empty()) throw std::invalid_argument(why);
  if (!jitter_rng_) throw std::bad_alloc();
  gsl_rng_set(jitter_rng_.get(), config_.seed ^ 0x6a09e667f3bcc909ULL);
  const bool pickoff = std::any_of(config_.gyros.begin(), config_.gyros.end(),
                                   [](const GyroParams& g) { return g.pickoff; });
  info_.kind = "sim";
  info_.identity = fmt::format("virtual-card seed {}", config_.seed);
  info_.clock = CardClock{config_.clock_hz};
  info_.channels = ChannelMap::sequential(config_.gyros.size(), pickoff);
  gyros_.reserve(config_.gyros.size());
  for (std::size_t i = 0; i < config_.gyros.size(); ++i) {
    gyros_.emplace_back(config_.gyros[i], config_.seed, i);
    info_.gyro_serials.push_back(fmt::format("SIM-{}", i));
  }
}

Tick VirtualCard::quantize(double t_s) {
  if (config_.jitter_s > 0.0) {
    const double z =
        std::clamp(gsl_ran_gaussian_ziggurat(jitter_rng_.get(), 1.0), -kJitterTruncateSigma, kJitterTruncateSigma);
    t_s += config_.jitter_s * z;
  }
  // The counter latches the clock count reached at the edge: ⌊t·f⌋, which for t ≥ 0 is the
  // conversion's truncation (std::floor would be a call into libm on baseline x86-64).
  return static_cast<Tick>(static_cast<std::int64_t>(std::max(t_s, 0.0) * config_.clock_hz));
}

bool VirtualCard::read(EventBlock& block) {
  block.clear();
  if (finished_) return false;
  const double t_end = std::min(t_ + config_.block_s, config_.duration_s);
  finished_ = t_end >= config_.duration_s;

  for (std::size_t g = 0; g < gyros_.size(); ++g) {
    scratch_.clear();
    gyros_[g].run_until(t_end, scratch_);
    const GyroChannels& ch = info_.channels.gyros()[g];
    for (const AnalogEdge& e : scratch_.edges) {
      const ChannelId id = e.role == SignalRole::a   ? ch.a
                           : e.role == SignalRole::b ? ch.b
                                                     : ch.pickoff.value_or(ch.a);
      held_.push_back(CrossingEvent{quantize(e.time_s), id, e.edge});
    }
    block.turnarounds.insert(block.turnarounds.end(), scratch_.turnarounds.begin(),
                             scratch_.turnarounds.end());
    block.error_samples.insert(block.error_samples.end(), scratch_.error_samples.begin(),
                               scratch_.error_samples.end());
  }
  // Each gyro's edges are in order already; several gyros or jitter interleave them.
  if (!std::is_sorted(held_.begin(), held_.end(), tick_order)) {
    std::stable_sort(held_.begin(), held_.end(), tick_order);
  }
  // Without jitter every edge before t_end has its final tick; with jitter, later edges can
  // still land before the newest ones, so keep back a guard band.
  const double guard_s = finished_ ? 0.0 : 2.0 * kJitterTruncateSigma * config_.jitter_s;
  const Tick complete = static_cast<Tick>(std::floor(std::max(t_end - guard_s, 0.0) * config_.clock_hz));
  const auto split = finished_ ? held_.end()
                               : std::partition_point(held_.begin(), held_.end(),
                                                      [&](const CrossingEvent& e) { return e.tick < complete; });
  block.events.assign(held_.begin(), split);
  held_.erase(held_.begin(), split);
  block.complete_until_tick = finished_ ? static_cast<Tick>(std::ceil(t_end * config_.clock_hz)) : complete;
  t_ = t_end;
  return true;
}

}  // namespace rlgc::sim
