// rlgc bench: the live session -- acquire from a card (or the virtual gyro, or a recording),
// compensate, record, and show it as it happens; Ctrl-C ends it cleanly.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>

#include <fmt/chrono.h>
#include <fmt/format.h>

#include "bounded_source.hpp"
#include "cli_error.hpp"
#include "commands.hpp"
#include "compensated_run.hpp"
#include "estimator_options.hpp"
#include "gyro_options.hpp"
#include "interrupt.hpp"
#include "json_file.hpp"
#include "live_view.hpp"
#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/paced_source.hpp"
#include "rlgc/daq/usb/card_listing.hpp"
#include "rlgc/daq/usb/usb_card.hpp"
#include "rlgc/replay/recording_reader.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/replay/replay_source.hpp"
#include "session_report.hpp"
#include "session_setup.hpp"
#include "source_spec.hpp"

namespace rlgc::cli {
namespace {

constexpr double kForever_s = 1e7;        // the virtual gyro's length when the session has none
constexpr double kArwRefresh_s = 2.0;     // the live ARW is recomputed this often
constexpr double kDefaultLatitude_deg = 37.0;

struct BenchOptions {
  std::string source = "auto";
  GyroOptions gyro;
  EstimatorOptions estimator;
  std::string output;
  bool no_record = false;
  std::string json_path;
  std::string usb_id = "1209:4c47";
  double wait_s = 0.0;
  double reconnect_s = 10.0;
  std::string pace = "auto";
  double refresh_hz = 4.0;
  bool quiet = false;
  double history_s = 600.0;
};

/// The source of a session with everything the rest needs to know about it.
struct OpenedSource {
  std::unique_ptr<EventSource> device;  // the virtual card, the USB card or the recording
  std::unique_ptr<PacedSource> paced;
  EventSource* read_from = nullptr;
  usb::UsbCard* usb = nullptr;
  std::string description;
  nlohmann::json metadata;
  std::vector<GyroCompensatorConfig> configs;
  std::vector<double> latitudes_deg;
  bool live = true;  // replay: false
};

std::string default_output_path(const std::string& identity) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::string id = identity;
  for (char& c : id) {
    if (c == '/' || c == ' ' || c == ':') c = '_';
  }
  return fmt::format("rlgc-bench-{}-{:%Y%m%d-%H%M%S}.rlg", id, utc);
}

OpenedSource open_sim(BenchOptions& o, bool paced) {
  OpenedSource s;
  auto card = std::make_unique<sim::VirtualCard>(o.gyro.card);
  s.metadata = virtual_card_metadata(*card);
  for (const auto& g : o.gyro.card.gyros) {
    s.configs.push_back(compensator_config(g, o.estimator.settings));
    s.latitudes_deg.push_back(g.latitude_deg);
  }
  const sim::GyroParams& p = o.gyro.card.gyros[0];
  s.description = fmt::format("virtual gyro{} ({} × {:g} m {}, {:g} MHz card{})",
                              o.gyro.card.gyros.size() > 1 ? "s" : "", o.gyro.card.gyros.size(), p.perimeter_m,
                              to_string(p.shape), o.gyro.card.clock_hz / 1e6, paced ? ", paced to the wall clock" : ", unpaced");
  s.device = std::move(card);
  s.read_from = s.device.get();
  if (paced) {
    s.paced = std::make_unique<PacedSource>(*s.device);
    s.read_from = s.paced.get();
  }
  return s;
}

OpenedSource open_usb(const BenchOptions& o, const std::string& serial) {
  usb::UsbCardOptions uo;
  parse_usb_id(o.usb_id, "--usb-id", uo.vendor_id, uo.product_id);
  uo.serial = serial;
  uo.wait_for_card_s = o.wait_s;
  uo.reconnect_s = o.reconnect_s;
  std::unique_ptr<usb::UsbCard> card;
  try {
    card = std::make_unique<usb::UsbCard>(uo);
  } catch (const usb::UsbError& e) {
    throw UsageError(e.what());
  }
  OpenedSource s;
  const SourceInfo& info = card->info();
  const usb::CardIdentity& id = card->identity();
  // The card knows nothing of the gyro: its constants come from the flags (later: the
  // gyro's calibration profile).
  nlohmann::json gyros = nlohmann::json::array();
  for (std::size_t g = 0; g < info.channels.gyro_count(); ++g) {
    s.configs.push_back(compensator_config(o.gyro.gyro, o.estimator.settings));
    s.latitudes_deg.push_back(o.gyro.gyro.latitude_deg);
    gyros.push_back({{"serial", info.gyro_serials[g]},
                     {"k_fringes_per_rad", o.gyro.gyro.k_fringes_per_rad()},
                     {"dither_freq_hz", o.gyro.gyro.dither_freq_hz},
                     {"latitude_deg", o.gyro.gyro.latitude_deg}});
  }
  s.metadata = {{"software_version", "rlgc 0.1.0"},
                {"source",
                 {{"kind", "usb"},
                  {"identity", info.identity},
                  {"firmware", id.firmware_string()},
                  {"card_channels", id.channel_count},
                  {"usb_id", o.usb_id}}},
                {"channels", rec::channel_map_json(info.channels)},
                {"gyros", gyros}};
  s.description = fmt::format("usb card {} (firmware {}, {:g} MHz, {} channels)", info.identity,
                              id.firmware_string(), id.clock_hz / 1e6, id.channel_count);
  s.usb = card.get();
  s.device = std::move(card);
  s.read_from = s.device.get();
  return s;
}

OpenedSource open_replay(const BenchOptions& o, const std::string& file, bool paced) {
  std::unique_ptr<rec::ReplaySource> replay;
  try {
    replay = std::make_unique<rec::ReplaySource>(file);
  } catch (const rec::RecordingError& e) {
    throw UsageError(e.what());
  }
  OpenedSource s;
  s.live = false;
  s.metadata = replay->reader().metadata();
  const nlohmann::json gyros = s.metadata.value("gyros", nlohmann::json::array());
  s.configs = configs_from_metadata(gyros, o.estimator.settings, replay->info().channels.gyro_count(), file);
  for (const auto& g : gyros) s.latitudes_deg.push_back(g.value("latitude_deg", kDefaultLatitude_deg));
  s.description = fmt::format("replay of {}{}", file, paced ? " (paced)" : "");
  s.device = std::move(replay);
  s.read_from = s.device.get();
  if (paced) {
    s.paced = std::make_unique<PacedSource>(*s.device);
    s.read_from = s.paced.get();
  }
  return s;
}

OpenedSource open_source(BenchOptions& o) {
  SourceSpec spec = parse_source_spec(o.source);
  std::uint16_t vid = 0;
  std::uint16_t pid = 0;
  parse_usb_id(o.usb_id, "--usb-id", vid, pid);  // checked whatever the source: a typo should not wait
  if (o.pace != "auto" && o.pace != "realtime" && o.pace != "max") {
    throw UsageError(fmt::format("--pace must be auto, realtime or max (got '{}')", o.pace));
  }
  if (spec.kind == SourceSpec::Kind::automatic) {
    std::vector<usb::CardListing> cards;
    try {
      cards = usb::list_cards(vid, pid);
    } catch (const usb::UsbError& e) {
      fmt::print(stderr, "rlgc: USB unavailable ({}); using the virtual gyro\n", e.what());
    }
    if (cards.empty()) {
      fmt::print(stderr, "rlgc: no counter card connected: using the virtual gyro\n");
      spec.kind = SourceSpec::Kind::sim;
    } else if (!cards[0].accessible) {
      throw UsageError(fmt::format("{} (or --source sim for the virtual gyro)", cards[0].problem));
    } else {
      spec.kind = SourceSpec::Kind::usb;
      spec.serial = cards[0].serial;
    }
  }
  switch (spec.kind) {
    case SourceSpec::Kind::sim: return open_sim(o, o.pace != "max");
    case SourceSpec::Kind::usb: return open_usb(o, spec.serial);
    case SourceSpec::Kind::replay: return open_replay(o, spec.file, o.pace == "realtime");
    case SourceSpec::Kind::automatic: break;
  }
  throw UsageError("--source: no source chosen");
}

double cpu_seconds(rusage& u) {
  getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

/// Live figures for one gyro from what the session holds so far.
LiveGyro live_gyro(const std::string& serial, const GyroSession& s, const GyroCompensator& g, double k,
                   std::optional<double>& arw_unc, std::optional<double>& arw_comp, bool refresh_arw) {
  LiveGyro v;
  v.serial = serial;
  v.events = s.events;
  v.turnarounds = s.turns.size();
  if (!s.angles.empty()) {
    const double to_deg = rad_to_deg(1.0 / (kTwoPi * k));  // beat phase (rad) → angle turned (deg)
    v.angle_uncompensated_deg = (s.angles.back().uncompensated_rad - s.angles.front().uncompensated_rad) * to_deg;
    v.angle_compensated_deg = (s.angles.back().compensated_rad - s.angles.front().compensated_rad) * to_deg;
  }
  if (refresh_arw) {
    const double steady = learning_end_s(s.turns);
    const AllanResult unc = allan_of_angles(s.angles, k, false, steady);
    const AllanResult comp = allan_of_angles(s.angles, k, true, steady);
    arw_unc = unc.noise.arw > 0.0 ? std::optional(rad_per_rt_s_to_deg_per_rt_h(unc.noise.arw)) : std::nullopt;
    arw_comp = comp.noise.arw > 0.0 ? std::optional(rad_per_rt_s_to_deg_per_rt_h(comp.noise.arw)) : std::nullopt;
  }
  v.arw_uncompensated_deg_rth = arw_unc;
  v.arw_compensated_deg_rth = arw_comp;
  if (g.model().samples() > 0) v.lockin_deg_per_s = rad_per_s_to_deg_per_s(g.model().lockin_rad_per_s());
  v.learning = !s.turns.empty() && s.turns.back().learning;
  return v;
}

void run_bench(const CLI::App& app, BenchOptions& o) {
  const double duration_s = o.gyro.card.duration_s;
  if (!(duration_s >= 0.0)) throw UsageError(fmt::format("--duration must be >= 0 s (got {})", duration_s));
  if (!(o.refresh_hz > 0.0 && o.refresh_hz <= 50.0)) throw UsageError("--refresh must be in (0, 50] Hz");
  if (!(o.wait_s >= 0.0) || !(o.reconnect_s >= 0.0)) throw UsageError("--wait and --reconnect must be >= 0 s");
  if (!(o.history_s >= 0.0)) throw UsageError(fmt::format("--history must be >= 0 s (got {})", o.history_s));
  if (duration_s == 0.0) o.gyro.card.duration_s = kForever_s;
  if (std::string why = o.gyro.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  if (std::string why = o.estimator.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  auto json = open_json("--json", o.json_path);
  const std::atomic<bool>& interrupted = interrupt_flag();

  OpenedSource src = open_source(o);
  const SourceInfo& info = src.read_from->info();
  const bool record = !o.no_record && (src.live || !o.output.empty());
  std::string output = o.output.empty() && record ? default_output_path(info.identity) : o.output;
  std::unique_ptr<rec::RecordingWriter> writer;
  if (record) {
    try {
      writer = std::make_unique<rec::RecordingWriter>(output, src.metadata, info.clock);
    } catch (const std::runtime_error& e) {
      throw UsageError(fmt::format("--output: {}", e.what()));
    }
  }
  fmt::print("source        {}\n", src.description);
  if (writer) fmt::print("recording     {}\n", output);
  std::fflush(stdout);

  Compensator compensator(info.channels, info.clock, src.configs);
  BoundedSource bounded(*src.read_from, duration_s, interrupted);
  LiveView view(o.refresh_hz, o.quiet);
  std::vector<std::optional<double>> arw_unc(src.configs.size());
  std::vector<std::optional<double>> arw_comp(src.configs.size());
  auto last_arw = std::chrono::steady_clock::now();
  std::uint64_t events_at_last_view = 0;
  double last_card_s = 0.0;
  double wall_at_last_view = 0.0;
  rusage usage{};
  const double cpu_start = cpu_seconds(usage);

  const SessionResult run = run_compensated(
      bounded, compensator,
      [&](double card_s, const SessionResult& so_far) {
        last_card_s = card_s;
        if (!view.due()) return;
        const auto now = std::chrono::steady_clock::now();
        const bool refresh_arw = now - last_arw >= std::chrono::duration<double>(kArwRefresh_s);
        if (refresh_arw) last_arw = now;
        LiveStatus st;
        st.source = src.description;
        st.card_s = card_s;
        st.wall_s = so_far.wall_s;
        st.duration_s = duration_s;
        st.events = so_far.events;
        const double dt = so_far.wall_s - wall_at_last_view;
        st.events_per_s = dt > 0.0 ? static_cast<double>(so_far.events - events_at_last_view) / dt : 0.0;
        events_at_last_view = so_far.events;
        wall_at_last_view = so_far.wall_s;
        st.gaps = so_far.gaps;
        if (writer) {
          const rec::WriterStats ws = writer->stats();
          st.dropped = ws.events_dropped;
          st.max_queue_events = ws.max_queue_events;
          st.recording = output;
        }
        for (std::size_t g = 0; g < so_far.gyros.size(); ++g) {
          st.gyros.push_back(live_gyro(info.gyro_serials.at(g), so_far.gyros[g], compensator.gyro(g),
                                       src.configs[g].k_fringes_per_rad, arw_unc[g], arw_comp[g], refresh_arw));
        }
        view.show(st);
      },
      [&](const EventBlock& b) {
        if (writer) (void)writer->push(b);
      },
      o.history_s);
  const double cpu_s = cpu_seconds(usage) - cpu_start;
  rec::WriterStats written;
  if (writer) written = writer->close();
  view.close();  // the summary follows on a fresh line

  // ---- summary ----
  nlohmann::json result;
  result["source"] = {{"kind", info.kind}, {"identity", info.identity}, {"description", src.description}};
  result["ended"] = bounded.why_ended();
  if (src.usb != nullptr && !src.usb->end_reason().empty()) result["source_end"] = src.usb->end_reason();
  result["events"] = run.events;
  result["gaps"] = run.gaps;
  // With a bounded history the per-gyro figures describe its last stretch, not the session.
  result["figures_cover_last_s"] = run.trimmed ? nlohmann::json(o.history_s) : nlohmann::json(nullptr);
  result["wall_time_s"] = run.wall_s;
  result["card_time_s"] = last_card_s;
  result["cpu_s"] = cpu_s;
  result["cpu_percent_of_one_core"] = run.wall_s > 0.0 ? 100.0 * cpu_s / run.wall_s : 0.0;
  result["max_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
  if (src.paced) result["pacing_max_lag_s"] = src.paced->max_lag_s();
  if (src.usb != nullptr) {
    const usb::UsbCardStats us = src.usb->stats();
    result["usb"] = {{"transfers", us.transfers},
                     {"packets", us.decoder.packets},
                     {"heartbeats", us.decoder.heartbeats},
                     {"lost_packets", us.decoder.lost_packets},
                     {"device_overflows", us.decoder.overflows},
                     {"bad_packets", us.decoder.bad_packets},
                     {"host_overruns", us.host_overruns},
                     {"max_handoff_depth_transfers", us.max_handoff_depth},
                     {"stalls", us.stalls},
                     {"reconnects", us.reconnects}};
  }
  if (writer) {
    result["recording"] = {{"path", output},
                           {"bytes", written.bytes},
                           {"events_written", written.events_written},
                           {"events_dropped", written.events_dropped},
                           {"max_queue_events", written.max_queue_events}};
  }
  result["gyros"] = nlohmann::json::array();
  for (std::size_t g = 0; g < run.gyros.size(); ++g) {
    const ReportContext ctx{src.configs[g].k_fringes_per_rad, src.configs[g].dither_freq_hz,
                            deg_to_rad(src.latitudes_deg.at(g)), o.estimator.accuracy_mil * kMil_rad};
    nlohmann::json j = compensation_report(run.gyros[g], compensator.gyro(g), ctx);
    j["serial"] = info.gyro_serials.at(g);
    j["events"] = run.gyros[g].events;
    result["gyros"].push_back(j);
  }

  fmt::print("ended         {}{}\n", bounded.why_ended(),
             result.contains("source_end") ? fmt::format(": {}", result["source_end"].get<std::string>()) : "");
  fmt::print("events        {} in {:.1f} s ({:.3f} M/s), {} gaps\n", run.events, run.wall_s,
             run.wall_s > 0.0 ? static_cast<double>(run.events) / run.wall_s / 1e6 : 0.0, run.gaps);
  if (run.trimmed) {
    fmt::print("figures       over the last {:g} s of the session (--history; memory stays bounded)\n", o.history_s);
  }
  for (std::size_t g = 0; g < run.gyros.size(); ++g) {
    fmt::print("gyro          {}\n", info.gyro_serials.at(g));
    print_compensation(result["gyros"][g]);
  }
  fmt::print("cpu           {:.1f} s ({:.0f} % of one core), max RSS {:.0f} MB\n", cpu_s,
             result["cpu_percent_of_one_core"].get<double>(), result["max_rss_mb"].get<double>());
  if (writer) {
    fmt::print("recording     {} ({} bytes, {} events, {} dropped, recorder queue max {} events)\n", output,
               written.bytes, written.events_written, written.events_dropped, written.max_queue_events);
  }
  if (json) json->write(result);
  if (!written.error.empty()) {
    throw std::runtime_error(fmt::format("--output: {}; the recording is intact up to its last complete chunk",
                                         written.error));
  }
}

}  // namespace

void register_bench(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  o->gyro.card.duration_s = 0.0;
  CLI::App* sub = app.add_subcommand(
      "bench", "Live bench session: acquire from a card (or the virtual gyro), compensate, record, show it live");
  sub->add_option("--source", o->source,
                  "auto (a connected card, else the virtual gyro) | sim | usb[:SERIAL] | replay:FILE")
      ->capture_default_str();
  add_gyro_options(*sub, o->gyro, "session length in card time (s); 0: until Ctrl-C");
  add_estimator_options(*sub, o->estimator);
  sub->add_option("--output", o->output,
                  "the recording to write (default: rlgc-bench-<source>-<UTC time>.rlg here; replay: none)");
  sub->add_flag("--no-record", o->no_record, "do not record the session");
  sub->add_option("--json", o->json_path, "write the summary as JSON to this file");
  sub->add_option("--usb-id", o->usb_id, "the card's USB VID:PID (hex)")->capture_default_str();
  sub->add_option("--wait", o->wait_s, "usb: wait this long for a card to be plugged in (s)")->capture_default_str();
  sub->add_option("--reconnect", o->reconnect_s,
                  "usb: after an unplug, wait this long for the card to come back (s; 0: end the session)")
      ->capture_default_str();
  sub->add_option("--pace", o->pace, "auto (virtual gyro in real time, replay as fast as possible) | realtime | max")
      ->capture_default_str();
  sub->add_option("--refresh", o->refresh_hz, "live view redraws per second (terminal)")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "no live view, only the summary");
  sub->add_option("--history", o->history_s,
                  "keep results of the last S s for the live ARW and the summary, so memory stays bounded "
                  "in long sessions (0: the whole session)")
      ->capture_default_str();
  sub->callback([sub, o] { run_bench(*sub, *o); });
}

}  // namespace rlgc::cli
