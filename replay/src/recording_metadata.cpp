// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/recording_metadata.hpp"

#include <fmt/format.h>

#include "rlgc/core/version.hpp"

namespace rlgc::rec {
namespace {

nlohmann::json profile_json(const RecordedProfile& p) {
  return {{"toml", p.toml}, {"hash", p.hash}, {"source", p.source}, {"source_hash", p.source_hash}};
}

RecordedGyro gyro_from(const nlohmann::json& g) {
  RecordedGyro r;
  r.serial = g.value("serial", "");
  r.k_fringes_per_rad = g.at("k_fringes_per_rad").get<double>();
  r.dither_freq_hz = g.at("dither_freq_hz").get<double>();
  if (g.contains("latitude_deg") && !g["latitude_deg"].is_null()) r.latitude_deg = g["latitude_deg"].get<double>();
  if (g.contains("params")) r.simulator_params = g["params"];
  if (g.contains("decode")) {
    const auto mode = parse_decode_mode(g["decode"].get<std::string>());
    if (!mode) throw std::runtime_error(fmt::format("gyro {}: unknown decode mode '{}'", r.serial, g["decode"].dump()));
    r.decode = *mode;
  } else if (r.simulator_params.is_object() && r.simulator_params.contains("detector")) {
    // Recordings written before "decode" existed carry the readout only in the simulator's
    // detector: a single-channel virtual gyro must not replay as quadrature.
    r.decode = r.simulator_params["detector"].value("quadrature", true) ? DecodeMode::quadrature
                                                                        : DecodeMode::single_channel;
  }
  if (g.contains("profile") && g["profile"].is_object()) {
    const auto& p = g["profile"];
    r.profile = RecordedProfile{p.at("toml").get<std::string>(), p.value("hash", ""), p.value("source", ""),
                                p.value("source_hash", "")};
  }
  return r;
}

}  // namespace

ChannelMap channel_map_from(const nlohmann::json& channels) {
  std::vector<GyroChannels> gyros;
  for (const auto& g : channels) {
    GyroChannels c{g.at("a").get<ChannelId>(), g.at("b").get<ChannelId>(), std::nullopt};
    if (g.contains("pickoff") && !g["pickoff"].is_null()) c.pickoff = g["pickoff"].get<ChannelId>();
    gyros.push_back(c);
  }
  return ChannelMap(std::move(gyros));
}

nlohmann::json channel_map_json(const ChannelMap& map) {
  nlohmann::json arr = nlohmann::json::array();
  for (const GyroChannels& g : map.gyros()) {
    arr.push_back({{"a", g.a}, {"b", g.b}, {"pickoff", g.pickoff ? nlohmann::json(*g.pickoff) : nlohmann::json()}});
  }
  return arr;
}

nlohmann::json RecordingMetadata::to_json() const {
  nlohmann::json source = source_details.is_object() ? source_details : nlohmann::json::object();
  source["kind"] = source_kind;
  source["identity"] = source_identity;
  nlohmann::json gs = nlohmann::json::array();
  for (const RecordedGyro& g : gyros) {
    nlohmann::json j{{"serial", g.serial},
                     {"k_fringes_per_rad", g.k_fringes_per_rad},
                     {"dither_freq_hz", g.dither_freq_hz},
                     {"decode", std::string(to_string(g.decode))}};
    if (g.latitude_deg) j["latitude_deg"] = *g.latitude_deg;
    if (g.profile) j["profile"] = profile_json(*g.profile);
    if (!g.simulator_params.is_null()) j["params"] = g.simulator_params;
    gs.push_back(std::move(j));
  }
  nlohmann::json j{{"software_version", software_version.empty() ? std::string(kSoftwareVersion) : software_version},
                   {"source", source},
                   {"channels", channel_map_json(channels)},
                   {"gyros", gs}};
  if (!start_time_utc.empty()) j["start_time_utc"] = start_time_utc;
  if (!simulator.is_null()) j["simulator"] = simulator;
  if (!ptu.is_null()) j["ptu"] = ptu;
  if (!turnaround_table.is_null()) j["turnaround_table"] = turnaround_table;
  return j;
}

RecordingMetadata RecordingMetadata::from_json(const nlohmann::json& j) {
  RecordingMetadata m;
  try {
    m.format_version = j.value("format_version", std::uint16_t{0});
    m.software_version = j.value("software_version", "");
    m.start_time_utc = j.value("start_time_utc", "");
    m.clock_hz = j.value("clock_hz", 0.0);
    m.part = j.value("part", 0U);
    if (j.contains("source") && j["source"].is_object()) {
      m.source_details = j["source"];
      m.source_kind = m.source_details.value("kind", "");
      m.source_identity = m.source_details.value("identity", "");
      m.source_details.erase("kind");
      m.source_details.erase("identity");
    }
    if (!j.contains("channels")) throw std::runtime_error("no channel map (\"channels\")");
    try {
      m.channels = channel_map_from(j["channels"]);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("no usable channel map: ") + e.what());
    }
    for (const auto& g : j.value("gyros", nlohmann::json::array())) m.gyros.push_back(gyro_from(g));
    if (m.gyros.size() != m.channels.gyro_count()) {
      throw std::runtime_error(
          fmt::format("metadata describes {} gyros for {} channel groups", m.gyros.size(), m.channels.gyro_count()));
    }
    if (j.contains("simulator")) m.simulator = j["simulator"];
    if (j.contains("ptu")) m.ptu = j["ptu"];
    if (j.contains("turnaround_table")) m.turnaround_table = j["turnaround_table"];
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("malformed metadata: ") + e.what());
  }
  return m;
}

double RecordingMetadata::simulated_duration_s() const {
  return simulator.is_object() ? simulator.value("duration_s", 0.0) : 0.0;
}

}  // namespace rlgc::rec
