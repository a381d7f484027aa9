#include "session_setup.hpp"

#include <fmt/format.h>

#include "cli_error.hpp"
#include "gyro_metadata.hpp"
#include "rlgc/replay/replay_source.hpp"

namespace rlgc::cli {

GyroCompensatorConfig compensator_config(const sim::GyroParams& p, const EstimatorSettings& e) {
  GyroCompensatorConfig c;
  c.estimator = e;
  c.k_fringes_per_rad = p.k_fringes_per_rad();
  c.dither_freq_hz = p.dither_freq_hz;
  c.mode = p.detector.quadrature ? DecodeMode::quadrature : DecodeMode::single_channel;
  return c;
}

std::vector<GyroCompensatorConfig> configs_from_metadata(const nlohmann::json& gyros,
                                                         const EstimatorSettings& estimator,
                                                         std::size_t gyro_count, const std::string& file) {
  if (gyros.size() != gyro_count) {
    throw UsageError(fmt::format("{}: metadata describes {} gyros for {} channel groups", file, gyros.size(),
                                 gyro_count));
  }
  std::vector<GyroCompensatorConfig> configs;
  for (const auto& g : gyros) {
    GyroCompensatorConfig c;
    c.estimator = estimator;
    c.k_fringes_per_rad = g.at("k_fringes_per_rad").get<double>();
    c.dither_freq_hz = g.at("dither_freq_hz").get<double>();
    configs.push_back(c);
  }
  return configs;
}

nlohmann::json virtual_card_metadata(const sim::VirtualCard& card) {
  const sim::VirtualCardConfig& c = card.config();
  nlohmann::json gyros = nlohmann::json::array();
  for (std::size_t g = 0; g < c.gyros.size(); ++g) {
    const auto& p = c.gyros[g];
    gyros.push_back({{"serial", card.info().gyro_serials[g]},
                     {"k_fringes_per_rad", p.k_fringes_per_rad()},
                     {"dither_freq_hz", p.dither_freq_hz},
                     {"latitude_deg", p.latitude_deg},
                     {"params", gyro_params_json(p)}});
  }
  return {{"software_version", "rlgc 0.1.0"},
          {"source", {{"kind", card.info().kind}, {"identity", card.info().identity}}},
          {"channels", rec::channel_map_json(card.info().channels)},
          {"gyros", gyros},
          {"simulator",
           {{"seed", c.seed}, {"duration_s", c.duration_s}, {"jitter_s", c.jitter_s},
            {"clock_hz", c.clock_hz}, {"block_s", c.block_s}}}};
}

}  // namespace rlgc::cli
