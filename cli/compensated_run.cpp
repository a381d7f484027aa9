#include "compensated_run.hpp"

#include <algorithm>
#include <chrono>

namespace rlgc::cli {

namespace {
constexpr double kTrimSlack = 1.5;  // trim once the oldest is this many windows back

/// Drops the elements older than `keep_from_s` once the oldest is older than `trim_before_s`
/// (batches keep it amortised O(1) per element).
template <typename T>
bool trim_front(std::vector<T>& v, double keep_from_s, double trim_before_s) {
  if (v.empty() || v.front().time_s >= trim_before_s) return false;
  const auto first_kept = std::find_if(v.begin(), v.end(), [&](const T& x) { return x.time_s >= keep_from_s; });
  v.erase(v.begin(), first_kept);
  return true;
}
}  // namespace

SessionResult run_compensated(EventSource& source, Compensator& compensator, const ProgressFn& progress,
                              const std::function<void(const EventBlock&)>& sink, double history_s) {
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
    if (history_s > 0.0) {
      const double now_s = clock.seconds(block.complete_until_tick);
      for (GyroSession& g : r.gyros) {
        const bool a = trim_front(g.turns, now_s - history_s, now_s - kTrimSlack * history_s);
        const bool b = trim_front(g.angles, now_s - history_s, now_s - kTrimSlack * history_s);
        const bool c = trim_front(g.truth, now_s - history_s, now_s - kTrimSlack * history_s);
        r.trimmed = r.trimmed || a || b || c;
      }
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
