// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/sim_params_json.hpp"

#include <stdexcept>
#include <string>

namespace rlgc::sim {
namespace {
nlohmann::json harmonics_json(const std::vector<LockinHarmonic>& hs) {
  nlohmann::json a = nlohmann::json::array();
  for (const LockinHarmonic& h : hs) a.push_back({{"order", h.order}, {"relative", h.relative}, {"phase_rad", h.phase_rad}});
  return a;
}
}  // namespace

nlohmann::json gyro_params_json(const GyroParams& p) {
  const DetectorParams& d = p.detector;
  return {{"shape", std::string(to_string(p.shape))},
          {"length_m", p.perimeter_m},
          {"wavelength_m", p.wavelength_m},
          {"lockin_deg_per_s", p.lockin_deg_per_s},
          {"beta_rad", p.beta_rad},
          {"dither_freq_hz", p.dither_freq_hz},
          {"dither_amp_deg_per_s", p.dither_amp_deg_per_s},
          {"dither_noise", p.dither_noise},
          {"input_rate_deg_per_h", rad_per_s_to_deg_per_h(p.input_rate_rad_per_s())},
          {"latitude_deg", p.latitude_deg},
          {"rate_noise_deg_per_rt_h", p.rate_noise_deg_per_rt_h},
          {"lockin_drift", p.lockin_drift},
          {"beta_drift_rad_per_s", p.beta_drift_rad_per_s},
          {"drift_period_s", p.drift_period_s},
          {"lockin_harmonics", harmonics_json(p.lockin_harmonics)},
          {"lockin_walk_per_rt_s", p.lockin_walk_per_rt_s},
          {"beta_walk_rad_per_rt_s", p.beta_walk_rad_per_rt_s},
          {"lockin_warmup", p.lockin_warmup},
          {"beta_warmup_rad", p.beta_warmup_rad},
          {"warmup_time_s", p.warmup_time_s},
          {"dither_detune_hz", p.dither_detune_hz},
          {"dither_warmup_hz", p.dither_warmup_hz},
          {"dither_distortion", p.dither_distortion},
          {"pickoff", p.pickoff},
          {"k_fringes_per_rad", p.k_fringes_per_rad()},
          {"detector",
           {{"offset_a", d.offset_a}, {"offset_b", d.offset_b}, {"quadrature_error_rad", d.quadrature_error_rad},
            {"noise_rms", d.noise_rms}, {"noise_bandwidth_hz", d.noise_bandwidth_hz},
            {"hysteresis", d.hysteresis}, {"quadrature", d.quadrature}}},
          {"integrator",
           {{"max_phase_step_rad", p.integrator.max_phase_step_rad},
            {"max_time_step_s", p.integrator.max_time_step_s}}}};
}

GyroParams gyro_params_from_json(const nlohmann::json& j) {
  try {
    GyroParams p;
    const auto shape = parse_cavity_shape(j.at("shape").get<std::string>());
    if (!shape) throw std::runtime_error("unknown shape");
    p.shape = *shape;
    p.perimeter_m = j.at("length_m").get<double>();
    p.wavelength_m = j.at("wavelength_m").get<double>();
    p.lockin_deg_per_s = j.at("lockin_deg_per_s").get<double>();
    p.beta_rad = j.at("beta_rad").get<double>();
    p.dither_freq_hz = j.at("dither_freq_hz").get<double>();
    p.dither_amp_deg_per_s = j.at("dither_amp_deg_per_s").get<double>();
    p.dither_noise = j.at("dither_noise").get<double>();
    p.input_rate_deg_per_h = j.at("input_rate_deg_per_h").get<double>();
    p.latitude_deg = j.at("latitude_deg").get<double>();
    p.rate_noise_deg_per_rt_h = j.value("rate_noise_deg_per_rt_h", 0.0);
    p.lockin_drift = j.value("lockin_drift", 0.0);
    p.beta_drift_rad_per_s = j.value("beta_drift_rad_per_s", 0.0);
    p.drift_period_s = j.value("drift_period_s", p.drift_period_s);
    if (j.contains("lockin_harmonics")) {
      for (const auto& h : j["lockin_harmonics"]) {
        p.lockin_harmonics.push_back(
            LockinHarmonic{h.at("order").get<int>(), h.at("relative").get<double>(), h.at("phase_rad").get<double>()});
      }
    }
    p.lockin_walk_per_rt_s = j.value("lockin_walk_per_rt_s", 0.0);
    p.beta_walk_rad_per_rt_s = j.value("beta_walk_rad_per_rt_s", 0.0);
    p.lockin_warmup = j.value("lockin_warmup", 0.0);
    p.beta_warmup_rad = j.value("beta_warmup_rad", 0.0);
    p.warmup_time_s = j.value("warmup_time_s", p.warmup_time_s);
    p.dither_detune_hz = j.value("dither_detune_hz", 0.0);
    p.dither_warmup_hz = j.value("dither_warmup_hz", 0.0);
    p.dither_distortion = j.value("dither_distortion", 0.0);
    p.pickoff = j.value("pickoff", true);
    if (j.contains("detector")) {
      const auto& d = j["detector"];
      p.detector.offset_a = d.value("offset_a", 0.0);
      p.detector.offset_b = d.value("offset_b", 0.0);
      p.detector.quadrature_error_rad = d.value("quadrature_error_rad", 0.0);
      p.detector.noise_rms = d.value("noise_rms", 0.0);
      p.detector.noise_bandwidth_hz = d.value("noise_bandwidth_hz", p.detector.noise_bandwidth_hz);
      p.detector.hysteresis = d.value("hysteresis", 0.0);
      p.detector.quadrature = d.value("quadrature", true);
    }
    if (j.contains("integrator")) {
      const auto& i = j["integrator"];
      p.integrator.max_phase_step_rad = i.value("max_phase_step_rad", p.integrator.max_phase_step_rad);
      p.integrator.max_time_step_s = i.value("max_time_step_s", p.integrator.max_time_step_s);
    }
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("gyro parameters in the metadata: ") + e.what());
  }
}

nlohmann::json card_settings_json(const VirtualCardConfig& c) {
  return {{"seed", c.seed}, {"duration_s", c.duration_s}, {"jitter_s", c.jitter_s}, {"clock_hz", c.clock_hz},
          {"block_s", c.block_s}};
}

}  // namespace rlgc::sim
