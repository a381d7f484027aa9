#include "rlgc/replay/replay_source.hpp"

namespace rlgc::rec {

ChannelMap channel_map_from(const nlohmann::json& metadata) {
  std::vector<GyroChannels> gyros;
  for (const auto& g : metadata.at("channels")) {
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

ReplaySource::ReplaySource(const std::string& path) : reader_(path) {
  const nlohmann::json& m = reader_.metadata();
  info_.kind = "replay";
  info_.identity = path;
  info_.clock = reader_.clock();
  try {
    info_.channels = channel_map_from(m);
  } catch (const std::exception& e) {
    throw RecordingError(path + ": metadata has no usable channel map: " + e.what());
  }
  for (const auto& g : m.value("gyros", nlohmann::json::array())) info_.gyro_serials.push_back(g.value("serial", ""));
}

bool ReplaySource::read(EventBlock& block) {
  block.clear();
  if (!reader_.next(chunk_)) return false;
  block.events.swap(chunk_.events);
  block.gaps.swap(chunk_.gaps);
  block.turnarounds.swap(chunk_.turnarounds);
  block.error_samples.swap(chunk_.error_samples);
  block.complete_until_tick = chunk_.header.last_tick;
  return true;
}

}  // namespace rlgc::rec
