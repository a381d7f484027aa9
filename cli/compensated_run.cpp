#include "compensated_run.hpp"

#include <chrono>

namespace rlgc::cli {

SessionResult run_compensated(EventSource& source, Compensator& compensator, const ProgressFn& progress,
                              const std::function<void(const EventBlock&)>& sink) {
  const auto start = std::chrono::steady_clock::now();
  SessionResult r;
  r.gyros.resize(compensator.gyro_count());
  const ChannelMap& map = source.info().channels;
  const CardClock clock = source.info().clock;
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  EventBlock block;
  while (source.read(block)) {
    if (sink) sink(block);
    compensator.process(block);
    r.events += block.events.size();
    r.gaps += block.gaps.size();
    for (const CrossingEvent& e : block.events) {
      if (const auto route = map.route(e.channel)) ++r.gyros[route->gyro].events;
    }
    turns.clear();
    angles.clear();
    compensator.take(turns, angles);
    for (const auto& t : turns) r.gyros[t.gyro].turns.push_back(t);
    for (const auto& a : angles) r.gyros[a.gyro].angles.push_back(a);
    for (const auto& t : block.turnarounds) {
      if (t.gyro < r.gyros.size()) r.gyros[t.gyro].truth.push_back(t);
    }
    if (progress) {
      r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      progress(clock.seconds(block.complete_until_tick), r);
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace rlgc::cli
