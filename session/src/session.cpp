// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/session.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <thread>

#include <fmt/chrono.h>
#include <fmt/format.h>

#include "figures.hpp"
#include "edge_fit_cache.hpp"
#include "recorder.hpp"
#include "result_store.hpp"
#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/paced_source.hpp"
#include "rlgc/daq/read_ahead_source.hpp"
#include "rlgc/daq/usb/usb_card.hpp"
#include "rlgc/daq/virtual/sim_params_json.hpp"
#include "rlgc/daq/sigrok/sigrok_source.hpp"
#include "rlgc/replay/ptu_source.hpp"
#include "rlgc/replay/replay_source.hpp"
#include "rlgc/session/session_error.hpp"
#include "source_factory.hpp"

namespace rlgc::session {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double cpu_seconds(rusage& u) {
  getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

std::string default_recording_path(const std::string& prefix, const std::string& identity) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::string id = identity;
  for (char& c : id) {
    if (c == '/' || c == ' ' || c == ':') c = '_';
  }
  return fmt::format("{}-{}-{:%Y%m%d-%H%M%S}.rlg", prefix, id, utc);
}

rec::FsyncPolicy fsync_policy(FsyncMode m) {
  switch (m) {
    case FsyncMode::never: return rec::FsyncPolicy::never;
    case FsyncMode::chunk: return rec::FsyncPolicy::chunk;
    case FsyncMode::close: return rec::FsyncPolicy::close;
  }
  return rec::FsyncPolicy::close;
}

std::vector<calib::LoadedProfile> load_given(const std::vector<std::string>& paths) {
  std::vector<calib::LoadedProfile> out;
  for (const std::string& p : paths) {
    try {
      out.push_back(calib::load_profile(p));
    } catch (const calib::ProfileError& e) {
      throw SessionError(ErrorKind::config, std::string("profile ") + e.what(), "profile");
    }
  }
  return out;
}

/// Events per gyro for the live view and the summary, counted per channel in the event loop
/// (one increment per event, no route looked up: a route lookup per event was 6 % of a
/// replay's samples) and summed per gyro only when a figure is asked for.
class GyroEventCount {
 public:
  GyroEventCount(const ChannelMap& map, std::size_t gyros)
      : map_(map), per_channel_(map.channel_count(), 0), per_gyro_(gyros, 0) {}

  void add(const EventBlock& block) {
    const std::size_t channels = per_channel_.size();
    for (const CrossingEvent& e : block.events) {
      if (e.channel < channels) ++per_channel_[e.channel];
    }
  }

  [[nodiscard]] const std::vector<std::uint64_t>& per_gyro() {
    std::fill(per_gyro_.begin(), per_gyro_.end(), 0);
    for (std::size_t ch = 0; ch < per_channel_.size(); ++ch) {
      if (const auto route = map_.route(static_cast<ChannelId>(ch))) per_gyro_[route->gyro] += per_channel_[ch];
    }
    return per_gyro_;
  }

 private:
  const ChannelMap& map_;
  std::vector<std::uint64_t> per_channel_;
  std::vector<std::uint64_t> per_gyro_;
};

std::vector<calib::LoadedProfile> load_dir(const std::string& dir) {
  if (dir.empty()) return {};
  try {
    return calib::load_profile_dir(dir);
  } catch (const calib::ProfileError& e) {
    throw SessionError(ErrorKind::config, std::string("profile-dir ") + e.what(), "profile-dir");
  }
}

}  // namespace

/// Shows a compensator's windows to the observers, as they are fitted.
class WindowForwarder final : public WindowSink {
 public:
  WindowForwarder(std::size_t compensator, const std::vector<std::shared_ptr<SessionObserver>>& observers)
      : compensator_(compensator), observers_(observers) {}
  void on_window(std::size_t gyro, const TurnaroundWindow& window, std::uint32_t reversals,
                 std::uint64_t segment) override {
    for (const auto& o : observers_) o->on_window(compensator_, gyro, window, reversals, segment);
  }

 private:
  std::size_t compensator_;
  const std::vector<std::shared_ptr<SessionObserver>>& observers_;
};

struct Session::Impl {
  SessionConfig config;
  detail::OpenedSource source;
  SessionStart start;
  std::vector<Compensator> compensators;
  std::unique_ptr<detail::Recorder> recorder;
  std::unique_ptr<detail::EdgeFitCache> edge_fits;  // a file source's, unless switched off
  std::vector<std::shared_ptr<SessionObserver>> observers;
  std::vector<std::unique_ptr<WindowForwarder>> forwarders;
  std::unique_ptr<detail::ResultStore> store;
  bool ran = false;

  Impl(SessionConfig c, detail::OpenedSource s);
  /// Each compensator of each gyro learns where its angle comes from (pick-off or edges).
  void resolve_angle_sources(const ChannelMap& channels);
  rec::RecordingMetadata recording_metadata() const;
  SessionSnapshot snapshot(double card_s, double wall_s, std::uint64_t events, double events_per_s,
                           std::uint64_t gaps, const std::vector<std::uint64_t>& gyro_events, bool refresh_arw);
  SessionSummary summarize(double card_s, double wall_s, double cpu_s, double max_rss_mb, std::uint64_t events,
                           std::uint64_t gaps, const std::vector<std::uint64_t>& gyro_events, std::string ended);

  // The live ARW figures, recomputed now and then (they cost an Allan deviation).
  std::vector<std::optional<double>> arw_unc;
  std::vector<std::optional<double>> arw_comp;
};

void Session::Impl::resolve_angle_sources(const ChannelMap& channels) {
  for (std::size_t g = 0; g < start.gyros.size(); ++g) {
    const bool wired = g < channels.gyro_count() && channels.gyros()[g].pickoff.has_value();
    for (GyroCompensatorConfig& c : start.gyros[g].compensators) {
      c.angle_source = resolve_angle_source(c.angle_source);
      if (c.angle_source == AngleSource::pickoff && !wired) {
        throw SessionError(ErrorKind::config,
                           fmt::format("angle-from pickoff: gyro {} has no dither pick-off on this source; take the "
                                       "angle from the edges (angle-from edges or auto)",
                                       start.gyros[g].serial),
                           "angle-from");
      }
    }
  }
}

namespace {
/// A compensator's threads when the config leaves it open: one per core where a gyro takes
/// its angle from the edges (the fit is ≈ 75 ns a crossing: a 60-s three-gyro replay on this
/// project's two cores, 9.8–10.2 M events/s on one thread, 11.2–14.4 on two, as the VM
/// gives); one when every gyro takes the pick-off's, whose compensator is cheaper than the
/// file's decoding on the other core (106–118 M events/s on one thread, 79–81 on two).
unsigned default_threads(const std::vector<GyroCompensatorConfig>& configs) {
  const bool edges = std::any_of(configs.begin(), configs.end(), [](const GyroCompensatorConfig& c) {
    return resolve_angle_source(c.angle_source) == AngleSource::edges;
  });
  return edges ? std::max(std::thread::hardware_concurrency(), 1U) : 1U;
}
}  // namespace

Session::Impl::Impl(SessionConfig cfg, detail::OpenedSource opened) : config(std::move(cfg)), source(std::move(opened)) {
  if (!(config.duration_s >= 0.0)) {
    throw SessionError(ErrorKind::config, fmt::format("duration must be >= 0 s (got {})", config.duration_s), "duration");
  }
  if (!(config.history_s >= 0.0)) {
    throw SessionError(ErrorKind::config, fmt::format("history must be >= 0 s (got {})", config.history_s), "history");
  }
  const std::vector<calib::LoadedProfile> given = load_given(config.profile_paths);
  const std::vector<calib::LoadedProfile> from_dir = load_dir(config.profile_dir);
  const SourceInfo& info = source.read_from->info();
  start.notes = source.notes;
  start.gyros = detail::resolve_gyros(source.slots, source.card_serial, config, given, from_dir, start.notes);
  resolve_angle_sources(info.channels);
  for (std::size_t c = 0; c < config.compensators.size(); ++c) {
    std::vector<GyroCompensatorConfig> configs;
    for (const ResolvedGyro& g : start.gyros) configs.push_back(g.compensators[c]);
    const unsigned threads = config.compensator_threads > 0 ? config.compensator_threads : default_threads(configs);
    compensators.emplace_back(info.channels, info.clock, std::move(configs));
    compensators.back().set_threads(threads);
    start.compensators.push_back(config.compensators[c].name);
  }
  for (std::size_t c = 0; c < config.compensators.size(); ++c) {
    if (config.compensators[c].capture_crossings <= 0) continue;
    forwarders.push_back(std::make_unique<WindowForwarder>(c, observers));
    compensators[c].set_window_sink(forwarders.back().get());
  }
  start.source_kind = info.kind;
  start.source_identity = info.identity;
  start.description = source.description;
  start.live = source.live;
  start.clock_hz = info.clock.rate_hz;
  start.channels = info.channels;
  start.expected_duration_s = config.duration_s > 0.0 ? config.duration_s : source.expected_duration_s;
  if (config.recording.enabled) {
    const RecordingConfig& rc = config.recording;
    if (!(rc.rotate_mb >= 0.0) || !(rc.rotate_s >= 0.0)) {
      throw SessionError(ErrorKind::config, "rotate-mb and rotate-s must be >= 0", "rotate-mb");
    }
    rec::WriterOptions wo;
    wo.fsync = fsync_policy(rc.fsync);
    wo.rotate_bytes = static_cast<std::uint64_t>(rc.rotate_mb * 1e6);
    wo.rotate_s = rc.rotate_s;
    const std::string path = rc.path.empty() ? default_recording_path(rc.default_prefix, info.identity) : rc.path;
    recorder = std::make_unique<detail::Recorder>(path, recording_metadata(), info.clock, wo, !source.live);
    start.recording_path = path;
  }
  if (config.edge_fit_cache && !source.file_path.empty() && !source.live) {
    edge_fits = std::make_unique<detail::EdgeFitCache>(detail::EdgeFitCache::Of::replayed_file, source.file_path,
                                                       compensators, start.notes);
    // With every fit to take, the compensator costs what the pick-off's does, less than the
    // file's decoding on the other core: one thread (the 60-s three-gyro replay: 88–89 M
    // events/s on one, 77–81 on two).
    for (std::size_t c = 0; c < compensators.size(); ++c) {
      if (config.compensator_threads == 0 && edge_fits->feeds_every_gyro(c, compensators[c])) compensators[c].set_threads(1);
    }
  } else if (config.edge_fit_cache && recorder && !(config.recording.rotate_mb > 0.0 || config.recording.rotate_s > 0.0)) {
    // One file only: a rotated recording's parts are each replayed alone.
    edge_fits = std::make_unique<detail::EdgeFitCache>(detail::EdgeFitCache::Of::new_recording, start.recording_path,
                                                       compensators, start.notes);
  }
  // The whole-session Allan phase spills beside the recording (or to the temporary
  // directory): 8 bytes a sample on disk instead of the session's RAM.
  std::vector<std::vector<detail::ResultStore::GyroSetup>> setups;
  if (config.summarize) {
    for (const Compensator& comp : compensators) {
      auto& row = setups.emplace_back();
      for (std::size_t g = 0; g < start.gyros.size(); ++g) {
        const GyroCompensatorConfig& gc = comp.gyro(g).config();
        // The truth's cycles are the simulated dither's own (it may run off the nominal).
        const auto& sim = source.sim_params[g];
        const double memory = gc.estimator.forgetting < 1.0 ? 1.0 / (1.0 - gc.estimator.forgetting) : 0.0;
        row.push_back({gc.k_fringes_per_rad, sim ? sim->true_dither_freq_hz() : gc.dither_freq_hz, sim.has_value(),
                       static_cast<std::uint64_t>(memory)});
      }
    }
  }
  std::string spill_dir = std::filesystem::temp_directory_path().string();
  if (!start.recording_path.empty()) {
    const std::filesystem::path dir = std::filesystem::absolute(start.recording_path).parent_path();
    if (!dir.empty()) spill_dir = dir.string();
  }
  try {
    store = std::make_unique<detail::ResultStore>(setups, start.gyros.size(), spill_dir);
  } catch (const std::runtime_error& e) {
    throw SessionError(ErrorKind::io, e.what());
  }
  arw_unc.resize(start.gyros.size());
  arw_comp.resize(start.gyros.size());
}

rec::RecordingMetadata Session::Impl::recording_metadata() const {
  const SourceInfo& info = source.read_from->info();
  rec::RecordingMetadata m;
  m.source_kind = source.kind;
  m.source_identity = info.identity;
  m.source_details = source.source_details;
  m.channels = info.channels;
  for (std::size_t g = 0; g < start.gyros.size(); ++g) {
    const ResolvedGyro& r = start.gyros[g];
    rec::RecordedGyro rg;
    rg.serial = r.serial;
    rg.k_fringes_per_rad = r.profile.effective_k_fringes_per_rad();
    rg.dither_freq_hz = r.profile.effective_dither_freq_hz();
    rg.latitude_deg = r.latitude_deg;
    rg.decode = r.profile.effective_decode();
    const std::string toml = calib::to_toml(r.profile);
    rg.profile = rec::RecordedProfile{toml, calib::profile_hash(toml), r.profile_source, r.profile_source_hash};
    if (source.sim_params[g]) rg.simulator_params = sim::gyro_params_json(*source.sim_params[g]);
    m.gyros.push_back(std::move(rg));
  }
  m.simulator = source.simulator;
  m.ptu = source.ptu_header;
  // The recorder keeps the first compensator's turnarounds: say which, and with what settings.
  if (!start.compensators.empty()) {
    nlohmann::json estimators = nlohmann::json::array();
    for (const ResolvedGyro& r : start.gyros) {
      if (r.compensators.empty()) continue;
      const EstimatorSettings& e = r.compensators.front().estimator;
      estimators.push_back({{"gyro", r.serial}, {"kind", std::string(to_string(e.kind))}, {"skip", e.skip}, {"fit", e.fit}});
    }
    m.turnaround_table = {{"compensator", start.compensators.front()}, {"estimators", estimators}};
  }
  return m;
}

SessionSnapshot Session::Impl::snapshot(double card_s, double wall_s, std::uint64_t events, double events_per_s,
                                        std::uint64_t gaps, const std::vector<std::uint64_t>& gyro_events,
                                        bool refresh_arw) {
  SessionSnapshot s;
  s.card_s = card_s;
  s.wall_s = wall_s;
  s.duration_s = start.expected_duration_s;
  s.events = events;
  s.events_per_s = events_per_s;
  s.gaps = gaps;
  if (recorder) {
    const rec::WriterStats ws = recorder->stats();
    s.dropped = ws.events_dropped;
    s.max_queue_events = ws.max_queue_events;
    s.recording = recorder->path();
  }
  for (std::size_t g = 0; g < start.gyros.size(); ++g) {
    GyroSnapshot v;
    v.serial = start.gyros[g].serial;
    v.events = gyro_events[g];
    if (!compensators.empty() && config.summarize) {
      detail::GyroResults& r = store->results(0, g);
      const double k = compensators[0].gyro(g).config().k_fringes_per_rad;
      v.turnarounds = r.turns;
      if (r.first_angle) {
        const double to_deg = rad_to_deg(1.0 / (kTwoPi * k));  // beat phase (rad) → angle turned (deg)
        v.angle_uncompensated_deg = (r.last_angle->uncompensated_rad - r.first_angle->uncompensated_rad) * to_deg;
        v.angle_compensated_deg = (r.last_angle->compensated_rad - r.first_angle->compensated_rad) * to_deg;
      }
      if (refresh_arw) {
        // Whole-session figures: the running sums brought up to date, not a recomputation.
        const AllanResult unc = r.allan_uncompensated.result(detail::ResultStore::kLiveCatchUp_samples);
        const AllanResult comp = r.allan_compensated.result(detail::ResultStore::kLiveCatchUp_samples);
        arw_unc[g] = unc.noise.arw > 0.0 ? std::optional(rad_per_rt_s_to_deg_per_rt_h(unc.noise.arw)) : std::nullopt;
        arw_comp[g] = comp.noise.arw > 0.0 ? std::optional(rad_per_rt_s_to_deg_per_rt_h(comp.noise.arw)) : std::nullopt;
      }
      v.arw_uncompensated_deg_rth = arw_unc[g];
      v.arw_compensated_deg_rth = arw_comp[g];
      const LockinModel& model = compensators[0].gyro(g).model();
      if (model.learned()) {
        v.lockin_deg_per_s = rad_per_s_to_deg_per_s(model.lockin_rad_per_s());
        v.beta_rad = model.beta_rad();
      }
      v.learning = r.learning_now;
      v.model_health = r.health_now;
    }
    s.gyros.push_back(std::move(v));
  }
  return s;
}

SessionSummary Session::Impl::summarize(double card_s, double wall_s, double cpu_s, double max_rss_mb,
                                        std::uint64_t events, std::uint64_t gaps,
                                        const std::vector<std::uint64_t>& gyro_events, std::string ended) {
  SessionSummary r;
  r.source_kind = start.source_kind;
  r.source_identity = start.source_identity;
  r.description = start.description;
  r.ended = std::move(ended);
  if (source.usb != nullptr) r.source_end = source.usb->end_reason();
  r.events = events;
  r.gaps = gaps;
  r.wall_time_s = wall_s;
  r.card_time_s = card_s;
  r.cpu_s = cpu_s;
  r.max_rss_mb = max_rss_mb;
  if (source.paced) r.pacing_max_lag_s = source.paced->max_lag_s();
  if (source.usb != nullptr) {
    const usb::UsbCardStats us = source.usb->stats();
    r.usb = UsbFigures{us.transfers,       us.decoder.packets, us.decoder.heartbeats, us.decoder.lost_packets,
                       us.decoder.overflows, us.decoder.bad_packets, us.host_overruns,   us.stalls,
                       us.max_handoff_depth, us.reconnects};
  }
  if (recorder) {
    const rec::WriterStats w = recorder->close();
    if (edge_fits && edge_fits->of() == detail::EdgeFitCache::Of::new_recording) {
      edge_fits->finish(compensators, start.notes, w.events_dropped == 0 && w.error.empty() && w.files <= 1);
    }
    r.recording = RecordingFigures{recorder->path(),  w.bytes, w.chunks, w.events_written, w.events_dropped,
                                   w.max_queue_events, w.files, w.error, w.results_written, w.results_dropped};
  }
  if (source.replay != nullptr) {
    const rec::ReadDiagnostics& d = source.replay->reader().diagnostics();
    r.file = FileFigures{source.file_format, d.end_reason, d.chunks_bad, d.problems, 0, 0};
  } else if (source.ptu != nullptr) {
    r.file = FileFigures{source.file_format, "end of file", 0, {}, source.ptu->overflows(), source.ptu->unmapped_records()};
  } else if (source.sigrok != nullptr) {
    const std::vector<std::string> notes = source.sigrok->notes();
    if (!source.live) {
      r.file = FileFigures{source.file_format, notes.empty() ? "end of file" : "cut short", 0, notes, 0, 0};
    } else if (!notes.empty()) {
      r.source_end = notes.front();
    }
  }
  store->finish();
  for (std::size_t g = 0; g < start.gyros.size(); ++g) {
    const ResolvedGyro& rg = start.gyros[g];
    GyroSummary gs;
    gs.serial = rg.serial;
    gs.events = gyro_events[g];
    if (config.summarize) {
      if (source.sim_params[g]) {
        gs.simulator = detail::simulator_figures(store->truth(g), *source.sim_params[g], source.sim_duration_s);
      }
      for (std::size_t c = 0; c < compensators.size(); ++c) {
        gs.compensations.push_back(detail::compensation_figures(config.compensators[c].name, store->results(c, g),
                                                                compensators[c].gyro(g),
                                                                deg_to_rad(rg.latitude_deg),
                                                                config.accuracy_mil * kMil_rad));
      }
    }
    r.gyros.push_back(std::move(gs));
  }
  r.notes = start.notes;
  return r;
}

Session::Session(SessionConfig config) {
  detail::OpenedSource s = detail::open_source(config);
  impl_ = std::make_unique<Impl>(std::move(config), std::move(s));
}

Session::Session(SessionConfig config, std::unique_ptr<EventSource> source, bool live) {
  impl_ = std::make_unique<Impl>(std::move(config), detail::adopt_source(std::move(source), live));
}

Session::~Session() = default;

void Session::subscribe(std::shared_ptr<SessionObserver> observer) { impl_->observers.push_back(std::move(observer)); }

const SessionStart& Session::start() const { return impl_->start; }

SessionSummary Session::run(std::stop_token stop) {
  Impl& s = *impl_;
  if (s.ran) throw SessionError(ErrorKind::config, "a session runs once");
  s.ran = true;
  EventSource& source = *s.source.read_from;
  const ChannelMap& map = source.info().channels;
  const CardClock clock = source.info().clock;
  const auto wall_start = Clock::now();
  rusage usage{};
  const double cpu_start = cpu_seconds(usage);

  for (const auto& o : s.observers) o->on_start(s.start);
  std::uint64_t events = 0;
  std::uint64_t gaps = 0;
  GyroEventCount gyro_events(map, s.start.gyros.size());
  const auto per_gyro_events = [&]() -> const std::vector<std::uint64_t>& {
    return s.compensators.empty() ? gyro_events.per_gyro() : s.compensators.front().gyro_events();
  };
  double card_s = 0.0;
  std::string why_ended;
  bool stopping = false;
  auto last_snapshot = Clock::now();
  double max_snapshot_gap = 0.0;  // the live view's responsiveness (a late refresh)
  auto last_arw = Clock::now();
  std::uint64_t events_at_snapshot = 0;
  double wall_at_snapshot = 0.0;
  const auto snapshot_every = std::chrono::duration<double>(s.config.snapshot_interval_s);
  const auto arw_every = std::chrono::duration<double>(s.config.arw_refresh_s);
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  EventBlock block;
  // A compensator's results since the last call, to the store, the observers and the recording.
  const auto deliver = [&](std::size_t c) {
    turns.clear();
    angles.clear();
    s.compensators[c].take(turns, angles);
    if (s.config.summarize) s.store->add(c, turns, angles);
    for (const auto& o : s.observers) o->on_results(c, turns, angles);
    // The recording keeps the first compensator's turnaround table.
    if (c == 0 && s.recorder) s.recorder->record_turnarounds(turns);
  };
  try {
    for (;;) {
      if (!stopping) {
        const bool stop_now = stop.stop_requested();
        if (stop_now || (s.config.duration_s > 0.0 && card_s >= s.config.duration_s)) {
          stopping = true;
          why_ended = stop_now ? "stopped" : "duration reached";
          // A source with data in flight (a card) drains; the others end here.
          if (!source.request_stop()) break;
        }
      }
      if (!source.read(block)) {
        if (why_ended.empty()) why_ended = "source ended";
        break;
      }
      card_s = clock.seconds(block.complete_until_tick);
      if (s.recorder) s.recorder->on_block(block);
      for (const auto& o : s.observers) o->on_block(block);
      events += block.events.size();
      gaps += block.gaps.size();
      // The first compensator counts each gyro's events as it sorts them (GyroEventCount is
      // for a session without one).
      if (s.compensators.empty()) gyro_events.add(block);
      for (std::size_t c = 0; c < s.compensators.size(); ++c) {
        s.compensators[c].process(block);
        deliver(c);
      }
      if (s.config.summarize) s.store->add_truth(block.turnarounds);
      if (!s.observers.empty() && Clock::now() - last_snapshot >= snapshot_every) {
        const auto now = Clock::now();
        max_snapshot_gap = std::max(max_snapshot_gap, std::chrono::duration<double>(now - last_snapshot).count());
        last_snapshot = now;
        const bool refresh_arw = s.config.arw_refresh_s > 0.0 && last_snapshot - last_arw >= arw_every;
        if (refresh_arw) last_arw = last_snapshot;
        const double wall_s = seconds_since(wall_start);
        const double dt = wall_s - wall_at_snapshot;
        const double rate = dt > 0.0 ? static_cast<double>(events - events_at_snapshot) / dt : 0.0;
        events_at_snapshot = events;
        wall_at_snapshot = wall_s;
        const SessionSnapshot snap = s.snapshot(card_s, wall_s, events, rate, gaps, per_gyro_events(), refresh_arw);
        for (const auto& o : s.observers) o->on_snapshot(snap);
      }
    }
    // Samples the compensators held for their neighbours are not lost at the end.
    for (std::size_t c = 0; c < s.compensators.size(); ++c) {
      s.compensators[c].finish();
      deliver(c);
    }
  } catch (...) {
    if (s.source.read_ahead) s.source.read_ahead->finish();
    if (s.recorder) s.recorder->close();  // the file is closed cleanly whatever failed
    if (s.edge_fits) s.edge_fits->abandon();
    throw;
  }
  if (s.edge_fits && s.edge_fits->of() == detail::EdgeFitCache::Of::replayed_file) {
    s.edge_fits->finish(s.compensators, s.start.notes);
  }
  // The file's own figures (chunks, problems) are read below: its reader must be idle.
  if (s.source.read_ahead) s.source.read_ahead->finish();
  const double wall_s = seconds_since(wall_start);
  const double cpu_s = cpu_seconds(usage) - cpu_start;
  SessionSummary summary = s.summarize(card_s, wall_s, cpu_s, static_cast<double>(usage.ru_maxrss) / 1024.0, events,
                                       gaps, per_gyro_events(), why_ended);
  if (!s.observers.empty() && max_snapshot_gap > 0.0) {
    summary.snapshot_interval_s = s.config.snapshot_interval_s;
    summary.snapshot_max_gap_s = max_snapshot_gap;
  }
  for (const auto& o : s.observers) o->on_end(summary);
  return summary;
}

}  // namespace rlgc::session
