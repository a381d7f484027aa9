// SPDX-License-Identifier: GPL-3.0-or-later
#include "source_factory.hpp"

#include <fmt/format.h>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/daq/paced_source.hpp"
#include "rlgc/daq/read_ahead_source.hpp"
#include "rlgc/daq/sigrok/sigrok_source.hpp"
#include "rlgc/daq/usb/card_listing.hpp"
#include "rlgc/daq/usb/usb_card.hpp"
#include "rlgc/daq/virtual/sim_params_json.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/replay/ptu_source.hpp"
#include "rlgc/replay/replay_source.hpp"
#include "rlgc/session/session_error.hpp"
#include "rlgc/session/source_spec.hpp"

namespace rlgc::session::detail {
namespace {

/// The virtual gyro's length when the session has none: runs until stopped.
constexpr double kForever_s = 1e7;

/// What a virtual gyro is, as the source layer of its profile.
calib::GyroProfile described_by_physics(const sim::GyroParams& p, const std::string& serial) {
  calib::GyroProfile d;
  d.gyro.serial = serial;
  d.gyro.shape = p.shape;
  d.gyro.perimeter_m = p.perimeter_m;
  d.gyro.k_fringes_per_rad = p.k_fringes_per_rad();
  d.gyro.k_source = calib::KSource::geometry;
  d.gyro.dither_freq_hz = p.dither_freq_hz;
  d.gyro.dither_peak_rate_deg_per_s = p.dither_amp_deg_per_s;
  d.readout.decode = p.detector.quadrature ? DecodeMode::quadrature : DecodeMode::single_channel;
  return d;
}

/// A recorded gyro as the source layer: its embedded profile if the recording has one, else
/// what older recordings say (K, dither, readout, and the virtual gyro's geometry).
calib::GyroProfile described_by_recording(const rec::RecordedGyro& g, const std::string& file) {
  if (g.profile) {
    try {
      return calib::parse_profile(g.profile->toml, fmt::format("{} (profile of gyro {})", file, g.serial)).profile;
    } catch (const calib::ProfileError& e) {
      throw SessionError(ErrorKind::config, e.what());
    }
  }
  calib::GyroProfile d;
  d.gyro.serial = g.serial;
  d.gyro.k_fringes_per_rad = g.k_fringes_per_rad;
  d.gyro.k_source = calib::KSource::geometry;
  d.gyro.dither_freq_hz = g.dither_freq_hz;
  d.readout.decode = g.decode;
  if (g.simulator_params.is_object()) {
    try {
      const sim::GyroParams p = sim::gyro_params_from_json(g.simulator_params);
      d.gyro.shape = p.shape;
      d.gyro.perimeter_m = p.perimeter_m;
      d.gyro.dither_peak_rate_deg_per_s = p.dither_amp_deg_per_s;
    } catch (const std::exception&) {  // the virtual gyro's geometry is only a description here
    }
  }
  return d;
}

void wrap_paced(OpenedSource& s, double speed) {
  s.paced = std::make_unique<PacedSource>(*s.device, speed);
  s.read_from = s.paced.get();
}

/// A file read whole and as fast as possible is read on its own thread, a few blocks ahead
/// of the compensator. Not with --duration: then the file's diagnostics would count chunks
/// read ahead past the end of the session.
void wrap_read_ahead(OpenedSource& s, const SessionConfig& c) {
  if (c.duration_s > 0.0) return;
  s.read_ahead = std::make_unique<ReadAheadSource>(*s.device);
  s.read_from = s.read_ahead.get();
}

OpenedSource open_sim(const SessionConfig& c) {
  sim::VirtualCardConfig card_config = c.source.simulator;
  card_config.duration_s = c.duration_s > 0.0 ? c.duration_s : kForever_s;
  if (std::string why = sim::validate(card_config); !why.empty()) {
    throw SessionError(ErrorKind::config, why, why.substr(0, why.find_first_of(" :(")));
  }
  OpenedSource s;
  auto card = std::make_unique<sim::VirtualCard>(card_config);
  s.kind = "sim";
  s.card_serial = card->info().identity;
  s.simulator = sim::card_settings_json(card_config);
  s.sim_duration_s = card_config.duration_s;
  s.expected_duration_s = c.duration_s;
  for (std::size_t g = 0; g < card_config.gyros.size(); ++g) {
    const sim::GyroParams& p = card_config.gyros[g];
    const std::string& name = card->info().gyro_serials[g];
    s.slots.push_back(GyroSlot{name, described_by_physics(p, name), "the virtual gyro", p.latitude_deg});
    s.sim_params.emplace_back(p);
  }
  const bool paced = c.source.pacing != Pacing::max;
  const double speed = c.source.pacing == Pacing::paced ? c.source.speed : 1.0;
  const sim::GyroParams& p = card_config.gyros[0];
  s.description = fmt::format("virtual gyro{} ({} × {:g} m {}, {:g} MHz card{})", card_config.gyros.size() > 1 ? "s" : "",
                              card_config.gyros.size(), p.perimeter_m, to_string(p.shape), card_config.clock_hz / 1e6,
                              !paced       ? ", unpaced"
                              : speed == 1.0 ? ", paced to the wall clock"
                                             : fmt::format(", paced at {:g}× real time", speed));
  s.device = std::move(card);
  s.read_from = s.device.get();
  if (paced) wrap_paced(s, speed);
  return s;
}

OpenedSource open_usb(const SessionConfig& c, const std::string& serial) {
  usb::UsbCardOptions uo;
  uo.vendor_id = c.source.usb.vendor_id;
  uo.product_id = c.source.usb.product_id;
  uo.serial = serial;
  uo.wait_for_card_s = c.source.usb.wait_s;
  uo.reconnect_s = c.source.usb.reconnect_s;
  std::unique_ptr<usb::UsbCard> card;
  try {
    card = std::make_unique<usb::UsbCard>(uo);
  } catch (const usb::UsbError& e) {
    throw SessionError(ErrorKind::source, e.what());
  }
  OpenedSource s;
  const SourceInfo& info = card->info();
  const usb::CardIdentity& id = card->identity();
  s.kind = "usb";
  s.card_serial = info.identity;
  // The card knows nothing of the gyros: their constants come from profiles and flags.
  for (const std::string& name : info.gyro_serials) s.slots.push_back(GyroSlot{name, {}, {}, std::nullopt});
  s.sim_params.resize(s.slots.size());
  s.source_details = {{"firmware", id.firmware_string()},
                      {"card_channels", id.channel_count},
                      {"usb_id", usb_id_string(uo.vendor_id, uo.product_id)}};
  s.description = fmt::format("usb card {} (firmware {}, {:g} MHz, {} channels)", info.identity,
                              id.firmware_string(), id.clock_hz / 1e6, id.channel_count);
  s.usb = card.get();
  s.device = std::move(card);
  s.read_from = s.device.get();
  return s;
}

OpenedSource open_recording(const SessionConfig& c, const std::string& file) {
  std::unique_ptr<rec::ReplaySource> replay;
  try {
    replay = std::make_unique<rec::ReplaySource>(file);
  } catch (const rec::RecordingError& e) {
    throw SessionError(ErrorKind::config, e.what());
  }
  OpenedSource s;
  s.kind = "replay";
  s.live = false;
  s.file_format = "rlgc recording";
  const rec::RecordingMetadata& m = replay->reader().metadata();
  for (const rec::RecordedGyro& g : m.gyros) {
    s.slots.push_back(GyroSlot{g.serial, described_by_recording(g, file), "recording " + file, g.latitude_deg});
    std::optional<sim::GyroParams> params;
    if (g.simulator_params.is_object()) {
      try {
        params = sim::gyro_params_from_json(g.simulator_params);
      } catch (const std::exception& e) {
        s.notes.push_back(fmt::format("{}: gyro {}: no truth figures ({})", file, g.serial, e.what()));
      }
    }
    s.sim_params.push_back(params);
  }
  s.card_serial = m.source_identity;  // the card it was recorded from, for profiles that name it
  s.source_details = m.source_details;
  s.source_details["recorded_from"] = {{"kind", m.source_kind}, {"identity", m.source_identity}};
  s.simulator = m.simulator;
  s.sim_duration_s = m.simulated_duration_s();
  s.expected_duration_s = s.sim_duration_s;
  const bool paced = c.source.pacing == Pacing::paced;
  s.description = fmt::format("replay of {}{}", file, paced ? " (paced)" : "");
  s.replay = replay.get();
  s.device = std::move(replay);
  s.read_from = s.device.get();
  if (paced) {
    wrap_paced(s, c.source.speed);
  } else {
    wrap_read_ahead(s, c);
  }
  return s;
}

OpenedSource open_ptu(const SessionConfig& c, const std::string& file) {
  if (c.source.ptu_map.empty()) {
    throw SessionError(ErrorKind::config, "map is needed for a PTU file, e.g. --map 1:A+,2:A-,3:B+,4:B-", "map");
  }
  std::unique_ptr<rec::PtuSource> ptu;
  try {
    ptu = std::make_unique<rec::PtuSource>(file, rec::parse_ptu_map(c.source.ptu_map));
  } catch (const rec::PtuError& e) {
    throw SessionError(ErrorKind::config, e.what());
  }
  OpenedSource s;
  s.kind = "ptu";
  s.live = false;
  s.file_format = ptu->header().format_name;
  // A time tagger knows nothing of the gyro: profiles and flags describe it.
  for (const std::string& name : ptu->info().gyro_serials) s.slots.push_back(GyroSlot{name, {}, {}, std::nullopt});
  s.sim_params.resize(s.slots.size());
  s.ptu_header = {{"record_type", ptu->header().format_name},
                  {"resolution_s", ptu->header().resolution_s},
                  {"records", ptu->header().records},
                  {"tags", ptu->header().tags}};
  const bool paced = c.source.pacing == Pacing::paced;
  s.description = fmt::format("{} ({}){}", file, ptu->header().format_name, paced ? " (paced)" : "");
  s.ptu = ptu.get();
  s.device = std::move(ptu);
  s.read_from = s.device.get();
  if (paced) {
    wrap_paced(s, c.source.speed);
  } else {
    wrap_read_ahead(s, c);
  }
  return s;
}

/// A logic analyzer (live) or a sigrok session file: one path, as in PulseView.
OpenedSource open_sigrok(const SessionConfig& c, const std::string& file, const std::string& device) {
  sigrok::SigrokSourceOptions o;
  o.file = file;
  o.map = c.source.ptu_map;
  std::unique_ptr<sigrok::SigrokSource> src;
  try {
    if (file.empty()) {
      o.live = sigrok::parse_sigrok_device(device);
      o.live.samplerate_hz = c.source.samplerate_hz;
      o.live.duration_s = c.duration_s;
    }
    src = std::make_unique<sigrok::SigrokSource>(o);
  } catch (const sigrok::SigrokError& e) {
    const std::string what = e.what();
    const bool config = !file.empty() || what.find("--map") != std::string::npos || what.find("setting") != std::string::npos;
    throw SessionError(config ? ErrorKind::config : ErrorKind::source, what);
  }
  OpenedSource s;
  s.kind = "sigrok";
  s.live = src->live();
  s.card_serial = src->info().identity;
  // An analyzer knows nothing of the gyro: profiles and flags describe it.
  for (const std::string& name : src->info().gyro_serials) s.slots.push_back(GyroSlot{name, {}, {}, std::nullopt});
  s.sim_params.resize(s.slots.size());
  s.source_details = {{"samplerate_hz", src->samplerate_hz()}, {"map", src->map_text()}};
  if (!file.empty()) {
    const sigrok::SrMetadata& m = src->metadata();
    s.file_format = fmt::format("sigrok session file ({:g} Hz, {} channel(s), unitsize {})", m.samplerate_hz, m.total_probes, m.unitsize);
    s.source_details["sigrok_version"] = m.sigrok_version;
    s.source_details["unitsize"] = m.unitsize;
  }
  const bool paced = !s.live && c.source.pacing == Pacing::paced;
  s.description = fmt::format("{} at {:g} MHz, {}{}", src->description(), src->samplerate_hz() / 1e6, src->map_text(),
                              paced ? " (paced)" : "");
  s.sigrok = src.get();
  s.device = std::move(src);
  s.read_from = s.device.get();
  if (paced) wrap_paced(s, c.source.speed);
  return s;
}

}  // namespace

OpenedSource::OpenedSource() = default;
OpenedSource::~OpenedSource() = default;
OpenedSource::OpenedSource(OpenedSource&&) noexcept = default;
OpenedSource& OpenedSource::operator=(OpenedSource&&) noexcept = default;

OpenedSource open_source(const SessionConfig& c) {
  SourceSpec spec = parse_source_spec(c.source.spec);
  std::vector<std::string> notes;
  if (spec.kind == SourceSpec::Kind::automatic) {
    std::vector<usb::CardListing> cards;
    try {
      cards = usb::list_cards(c.source.usb.vendor_id, c.source.usb.product_id);
    } catch (const usb::UsbError& e) {
      notes.push_back(fmt::format("USB unavailable ({}); using the virtual gyro", e.what()));
    }
    if (cards.empty()) {
      if (notes.empty()) notes.emplace_back("no counter card connected: using the virtual gyro");
      spec.kind = SourceSpec::Kind::sim;
    } else if (!cards[0].accessible) {
      throw SessionError(ErrorKind::source, fmt::format("{} (or --source sim for the virtual gyro)", cards[0].problem));
    } else {
      spec.kind = SourceSpec::Kind::usb;
      spec.serial = cards[0].serial;
    }
  }
  OpenedSource s;
  switch (spec.kind) {
    case SourceSpec::Kind::sim: s = open_sim(c); break;
    case SourceSpec::Kind::usb: s = open_usb(c, spec.serial); break;
    case SourceSpec::Kind::sigrok: s = open_sigrok(c, "", spec.sigrok); break;
    case SourceSpec::Kind::file:
      switch (detect_file_kind(spec.file)) {
        case FileKind::ptu: s = open_ptu(c, spec.file); break;
        case FileKind::sigrok: s = open_sigrok(c, spec.file, ""); break;
        case FileKind::recording:
        case FileKind::unknown: s = open_recording(c, spec.file); break;  // the reader says why it is not one
      }
      s.file_path = spec.file;
      break;
    case SourceSpec::Kind::automatic: throw SessionError(ErrorKind::config, "source: none chosen", "source");
  }
  s.notes.insert(s.notes.begin(), notes.begin(), notes.end());
  return s;
}

OpenedSource adopt_source(std::unique_ptr<EventSource> source, bool live) {
  OpenedSource s;
  const SourceInfo& info = source->info();
  s.kind = info.kind;
  s.live = live;
  s.description = fmt::format("{} {}", info.kind, info.identity);
  for (std::size_t g = 0; g < info.channels.gyro_count(); ++g) {
    const std::string name = g < info.gyro_serials.size() ? info.gyro_serials[g] : fmt::format("G{}", g);
    s.slots.push_back(GyroSlot{name, {}, {}, std::nullopt});
  }
  s.sim_params.resize(s.slots.size());
  s.device = std::move(source);
  s.read_from = s.device.get();
  return s;
}

}  // namespace rlgc::session::detail
