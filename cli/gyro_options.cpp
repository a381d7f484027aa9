#include "gyro_options.hpp"

#include <fmt/format.h>

namespace rlgc::cli {

void add_gyro_options(CLI::App& app, GyroOptions& o, const char* duration_help) {
  sim::GyroParams& g = o.gyro;
  sim::DetectorParams& d = g.detector;
  app.add_option("--length", g.perimeter_m, "cavity perimeter L (m)")->capture_default_str();
  app.add_option("--shape", o.shape, "cavity shape: triangle|square")->capture_default_str();
  app.add_option("--lockin", g.lockin_deg_per_s, "lock-in rate Ω_L (deg/s)")->capture_default_str();
  app.add_option("--beta", g.beta_rad, "backscatter phase β (rad)")->capture_default_str();
  app.add_option("--dither-freq", g.dither_freq_hz, "dither frequency f_d (Hz)")->capture_default_str();
  app.add_option("--dither-amp", g.dither_amp_deg_per_s, "mean peak dither rate Ω_d (deg/s)")
      ->capture_default_str();
  app.add_option("--dither-noise", g.dither_noise,
                 "per-cycle dither amplitude noise, RMS fraction of Ω_d")->capture_default_str();
  app.add_option("--input-rate", g.input_rate_deg_per_h,
                 "input rate Ω_in (deg/h); default: vertical earth rate at --latitude");
  app.add_option("--latitude", g.latitude_deg, "bench latitude (deg)")->capture_default_str();
  app.add_option("--rate-noise", g.rate_noise_deg_per_rt_h,
                 "white rate noise, the quantum limit (deg/rt-h; ~1e-4 for 30 cm)")
      ->capture_default_str();
  app.add_option("--lockin-drift", g.lockin_drift,
                 "slow drift of Ω_L, fraction (sinusoidal over --drift-period)")->capture_default_str();
  app.add_option("--beta-drift", g.beta_drift_rad_per_s, "drift of β (rad/s)")->capture_default_str();
  app.add_option("--drift-period", g.drift_period_s, "period of the Ω_L drift (s)")->capture_default_str();
  app.add_flag("--pickoff,!--no-pickoff", g.pickoff,
               "timestamp the dither pick-off's zero crossings (default on; strips the dither)");
  app.add_option("--offset-a", d.offset_a, "comparator offset on A (fraction of amplitude)")
      ->capture_default_str();
  app.add_option("--offset-b", d.offset_b, "comparator offset on B (fraction of amplitude)")
      ->capture_default_str();
  app.add_option("--quad-error", d.quadrature_error_rad, "quadrature-angle error of B (rad)")
      ->capture_default_str();
  app.add_option("--detector-noise", d.noise_rms, "detector noise RMS (fraction of amplitude)")
      ->capture_default_str();
  app.add_option("--noise-bandwidth", d.noise_bandwidth_hz, "detector noise bandwidth (Hz)")
      ->capture_default_str();
  app.add_option("--hysteresis", d.hysteresis, "comparator hysteresis (fraction of amplitude)")
      ->capture_default_str();
  app.add_option("--clock", o.card.clock_hz, "card clock rate (Hz); 20e6 and 100e6 are the paper's")
      ->capture_default_str();
  app.add_option("--jitter", o.card.jitter_s, "RMS timestamp jitter (s)")->capture_default_str();
  app.add_option("--channels", o.channels, "readout: quad (A and B) | single (A only, the paper's)")
      ->capture_default_str();
  app.add_option("--duration", o.card.duration_s, duration_help)->capture_default_str();
  app.add_option("--seed", o.card.seed, "random seed; the same seed gives the same run")
      ->capture_default_str();
  app.add_option("--gyros", o.gyro_count, "number of identical gyros on the card")
      ->capture_default_str();
}

std::string GyroOptions::finish() {
  const auto shape_value = parse_cavity_shape(shape);
  if (!shape_value) return fmt::format("shape must be triangle or square (got '{}')", shape);
  gyro.shape = *shape_value;
  if (channels != "quad" && channels != "single") {
    return fmt::format("channels must be quad or single (got '{}')", channels);
  }
  if (gyro_count < 1 || gyro_count > 16) {
    return fmt::format("gyros must be between 1 and 16 (got {})", gyro_count);
  }
  card.gyros.assign(static_cast<std::size_t>(gyro_count), gyro);
  return sim::validate(card);
}

}  // namespace rlgc::cli
