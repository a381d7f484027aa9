// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/frontend/flags.hpp"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "rlgc/frontend/usage_error.hpp"
#include "rlgc/session/source_spec.hpp"

namespace rlgc::frontend {
namespace {

bool given(const CLI::Option* o) { return o != nullptr && o->count() > 0; }

}  // namespace

void GyroFlags::add(CLI::App& app) {
  given_ = {app.add_option("--length", length_m, "cavity perimeter L (m)")->capture_default_str(),
            app.add_option("--shape", shape, "cavity shape: triangle|square")->capture_default_str(),
            app.add_option("--dither-freq", dither_freq_hz, "dither frequency f_d (Hz)")->capture_default_str(),
            app.add_option("--latitude", latitude_deg, "bench latitude (deg)")->capture_default_str()};
}

void GyroFlags::apply(session::SessionConfig& c) const {
  const auto s = parse_cavity_shape(shape);
  if (!s) throw UsageError(fmt::format("--shape must be triangle or square (got '{}')", shape));
  if (given(given_[0])) {
    if (!(std::isfinite(length_m) && length_m > 0.0)) {
      throw UsageError(fmt::format("--length must be > 0 m (got {})", length_m));
    }
    c.overrides.gyro.perimeter_m = length_m;
  }
  if (given(given_[1])) c.overrides.gyro.shape = *s;
  if (given(given_[2])) {
    if (!(std::isfinite(dither_freq_hz) && dither_freq_hz > 0.0)) {
      throw UsageError(fmt::format("--dither-freq must be > 0 Hz (got {})", dither_freq_hz));
    }
    c.overrides.gyro.dither_freq_hz = dither_freq_hz;
  }
  if (given(given_[3])) {
    if (!(std::isfinite(latitude_deg) && std::abs(latitude_deg) <= 90.0)) {
      throw UsageError(fmt::format("--latitude must be within [-90, 90] deg (got {})", latitude_deg));
    }
    c.latitude_deg = latitude_deg;
  }
}

void SimFlags::add(CLI::App& app) {
  sim::GyroParams& g = gyro;
  sim::DetectorParams& d = g.detector;
  physics_ = {
      app.add_option("--lockin", g.lockin_deg_per_s, "virtual gyro: lock-in rate Ω_L (deg/s)")->capture_default_str(),
      app.add_option("--beta", g.beta_rad, "virtual gyro: backscatter phase β (rad)")->capture_default_str(),
      app.add_option("--dither-amp", g.dither_amp_deg_per_s, "virtual gyro: mean peak dither rate Ω_d (deg/s)")
          ->capture_default_str(),
      app.add_option("--dither-noise", g.dither_noise,
                     "virtual gyro: per-cycle dither amplitude noise, RMS fraction of Ω_d")
          ->capture_default_str(),
      app.add_option("--input-rate", g.input_rate_deg_per_h,
                     "virtual gyro: input rate Ω_in (deg/h); default: vertical earth rate at --latitude"),
      app.add_option("--rate-noise", g.rate_noise_deg_per_rt_h,
                     "virtual gyro: white rate noise, the quantum limit (deg/rt-h; ~1e-4 for 30 cm)")
          ->capture_default_str(),
      app.add_option("--lockin-drift", g.lockin_drift,
                     "virtual gyro: slow drift of Ω_L, fraction (sinusoidal over --drift-period)")
          ->capture_default_str(),
      app.add_option("--beta-drift", g.beta_drift_rad_per_s, "virtual gyro: drift of β (rad/s)")->capture_default_str(),
      app.add_option("--drift-period", g.drift_period_s, "virtual gyro: period of the Ω_L drift (s)")
          ->capture_default_str(),
      app.add_option("--lockin-harmonic", harmonics,
                     "virtual gyro: a harmonic of the lock-in term, n:h:phase for Ω_L·h·sin(nψ + phase); repeatable"),
      app.add_option("--lockin-walk", g.lockin_walk_per_rt_s,
                     "virtual gyro: random walk of Ω_L, RMS fraction after 1 s (per rt-s)")
          ->capture_default_str(),
      app.add_option("--beta-walk", g.beta_walk_rad_per_rt_s, "virtual gyro: random walk of β (rad/rt-s)")
          ->capture_default_str(),
      app.add_option("--lockin-warmup", g.lockin_warmup,
                     "virtual gyro: warm-up change of Ω_L, fraction, approached as 1 - exp(-t/--warmup-time)")
          ->capture_default_str(),
      app.add_option("--beta-warmup", g.beta_warmup_rad, "virtual gyro: warm-up change of β (rad)")
          ->capture_default_str(),
      app.add_option("--warmup-time", g.warmup_time_s, "virtual gyro: time constant of the warm-up (s)")
          ->capture_default_str(),
      app.add_option("--dither-detune", g.dither_detune_hz,
                     "virtual gyro: the dither runs this far from --dither-freq, which the compensator is told (Hz)")
          ->capture_default_str(),
      app.add_option("--dither-warmup", g.dither_warmup_hz,
                     "virtual gyro: the dither's resonance moves by this much as the gyro warms, approached as "
                     "1 - exp(-t/--warmup-time); the compensator is not told (Hz)")
          ->capture_default_str(),
      app.add_option("--dither-distortion", g.dither_distortion,
                     "virtual gyro: third harmonic of the dither rate, fraction of the fundamental")
          ->capture_default_str(),
      app.add_flag("--pickoff,!--no-pickoff", g.pickoff,
                   "virtual gyro: timestamp the dither pick-off's zero crossings (default on; strips the dither)"),
      app.add_option("--offset-a", d.offset_a, "virtual gyro: comparator offset on A (fraction of amplitude)")
          ->capture_default_str(),
      app.add_option("--offset-b", d.offset_b, "virtual gyro: comparator offset on B (fraction of amplitude)")
          ->capture_default_str(),
      app.add_option("--quad-error", d.quadrature_error_rad, "virtual gyro: quadrature-angle error of B (rad)")
          ->capture_default_str(),
      app.add_option("--detector-noise", d.noise_rms, "virtual gyro: detector noise RMS (fraction of amplitude)")
          ->capture_default_str(),
      app.add_option("--noise-bandwidth", d.noise_bandwidth_hz, "virtual gyro: detector noise bandwidth (Hz)")
          ->capture_default_str(),
      app.add_option("--hysteresis", d.hysteresis, "virtual gyro: comparator hysteresis (fraction of amplitude)")
          ->capture_default_str(),
      app.add_option("--clock", card.clock_hz, "virtual card: clock rate (Hz); 20e6 and 100e6 are the paper's")
          ->capture_default_str(),
      app.add_option("--jitter", card.jitter_s, "virtual card: RMS timestamp jitter (s)")->capture_default_str(),
      app.add_option("--channels", channels, "virtual gyro: readout quad (A and B) | single (A only, the paper's)")
          ->capture_default_str(),
      app.add_option("--seed", card.seed, "virtual gyro: random seed; the same seed gives the same run")
          ->capture_default_str(),
      app.add_option("--gyros", gyro_count, "virtual card: number of identical gyros on it")->capture_default_str(),
  };
}

std::string SimFlags::first_given() const {
  for (const CLI::Option* o : physics_) {
    if (given(o)) return o->get_name();
  }
  return {};
}

void SimFlags::apply(session::SessionConfig& c, const GyroFlags& g) const {
  if (channels != "quad" && channels != "single") {
    throw UsageError(fmt::format("--channels must be quad or single (got '{}')", channels));
  }
  if (gyro_count < 1 || gyro_count > 16) {
    throw UsageError(fmt::format("--gyros must be between 1 and 16 (got {})", gyro_count));
  }
  sim::GyroParams p = gyro;
  p.shape = parse_cavity_shape(g.shape).value_or(defaults::kShape);
  p.perimeter_m = g.length_m;
  p.dither_freq_hz = g.dither_freq_hz;
  p.latitude_deg = g.latitude_deg;
  p.detector.quadrature = channels == "quad";
  for (const std::string& text : harmonics) {
    sim::LockinHarmonic h;
    char colon1 = 0;
    char colon2 = 0;
    std::istringstream in(text);
    if (!(in >> h.order >> colon1 >> h.relative >> colon2 >> h.phase_rad) || colon1 != ':' || colon2 != ':' ||
        !(in >> std::ws).eof()) {
      throw UsageError(fmt::format("--lockin-harmonic must be n:h:phase, e.g. 2:0.3:0.5 (got '{}')", text));
    }
    p.lockin_harmonics.push_back(h);
  }
  c.source.simulator = card;
  c.source.simulator.gyros.assign(static_cast<std::size_t>(gyro_count), p);
}

void EstimatorFlags::add(CLI::App& app) {
  EstimatorSettings& s = settings;
  given_ = {
      app.add_option("--estimator", name,
                     "turnaround estimator: none | paper (eqs. 7-9) | joint (shared-curvature fit) | "
                     "model (Fresnel prediction, Ω_L and β learned online)")
          ->capture_default_str(),
      app.add_option("--skip", s.skip, "joint/model: crossings nearest the turnaround skipped per side")
          ->capture_default_str(),
      app.add_option("--fit", s.fit, "joint/model: crossings fitted per side (at least 5)")->capture_default_str(),
      app.add_option("--paper-points", s.paper_points, "paper: crossings per side (3 or 4)")->capture_default_str(),
      app.add_flag("!--paper-all-crossings", s.paper_zero_crossings_only,
                   "paper: fit every quadrature crossing instead of only the zero crossings of sin ψ"),
      app.add_option("--forgetting", s.forgetting, "model: RLS forgetting factor (memory ≈ 1/(1-λ) turnarounds)")
          ->capture_default_str(),
      app.add_option("--model-warmup", s.model_warmup,
                     "model: turnarounds learned before the model's prediction is applied")
          ->capture_default_str(),
      app.add_option("--harmonics", s.harmonics,
                     "model: harmonics of the lock-in term it learns (1: the first-order term only; at most 3)")
          ->capture_default_str(),
      app.add_flag("--adaptive-memory,!--fixed-memory", s.adaptive_memory,
                   "model: follow drift with a bank of memories and trends (default) | one memory, 1/(1-forgetting)"),
      app.add_flag("--consistency-check,!--no-consistency-check", s.consistency_check,
                   "model: blend with the fits or fall back when the model disagrees with them beyond their noise (default)"),
  };
  app.add_option("--accuracy", accuracy_mil, "alignment accuracy for the alignment times (mil)")->capture_default_str();
  app.add_option("--angle-from", angle_from,
                 "the dither-free angle: auto (= edges) | edges (a fit of the dither motion to the beat's crossings; "
                 "no pick-off needed; over random gyros, 80 s each, the Allan ARW within -8/+13 % of the truth) | "
                 "pickoff (the beat phase at the pick-off's stamps: ≈ 15× less compensator time; on a smooth dither its "
                 "stamps' rounding leaves no compensated walk the Allan curve shows on 20 of those 24 gyros, but on a rough "
                 "one, a noisy drive or an amplitude drawn each cycle, it reads the walk that the edges' fit hides; "
                 "docs/angle-source-study.md, docs/independent-simulator.md)")
      ->capture_default_str();
  app.add_option("--pickoff-fit", pickoff_fit_periods,
                 "pick-off angle: each zero crossing's time fitted to this many same-direction crossings on each side, "
                 "averaging the card tick's rounding (a stamp the fit cannot explain by rounding is kept; 0: the "
                 "stamped times)")
      ->capture_default_str();
  app.add_option("--threads", threads,
                 "threads the compensator runs a card's gyros on, at most one per gyro (the same results with any "
                 "number; 0: one per core for the edges' angle, one for the pick-off's, which is cheaper than reading "
                 "the file)")
      ->capture_default_str();
  app.add_flag("--edge-fit-cache,!--no-edge-fit-cache", edge_fit_cache,
               "a file's edge fits: taken from FILE.edge-fits/ where an earlier replay left them for this very file "
               "and fit, and left there for the next (default; a recording comes with its own; the same results bit for "
               "bit, a three-gyro replay ≈ 6× faster) | "
               "every window fitted, nothing written");
}

void EstimatorFlags::apply(session::SessionConfig& c) const {
  calib::EstimatorSection& e = c.overrides.estimator;
  if (given(given_[0])) {
    const auto kind = parse_estimator(name);
    if (!kind) throw UsageError(fmt::format("--estimator must be none, paper, joint or model (got '{}')", name));
    e.kind = *kind;
  }
  if (given(given_[1])) e.skip = settings.skip;
  if (given(given_[2])) e.fit = settings.fit;
  if (given(given_[3])) e.paper_points = settings.paper_points;
  if (given(given_[4])) e.paper_zero_crossings_only = settings.paper_zero_crossings_only;
  if (given(given_[5])) e.forgetting = settings.forgetting;
  if (given(given_[6])) e.warmup = settings.model_warmup;
  if (given(given_[7])) e.harmonics = settings.harmonics;
  if (given(given_[8])) e.adaptive_memory = settings.adaptive_memory;
  if (given(given_[9])) e.consistency_check = settings.consistency_check;
  if (!(accuracy_mil > 0.0)) throw UsageError(fmt::format("--accuracy must be > 0 mil (got {})", accuracy_mil));
  const auto source = parse_angle_source(angle_from);
  if (!source) throw UsageError(fmt::format("--angle-from must be auto, pickoff or edges (got '{}')", angle_from));
  c.angle_source = *source;
  if (pickoff_fit_periods < 0 || pickoff_fit_periods > PickoffSmoothing::kMaxHalfWidth_periods) {
    throw UsageError(fmt::format("--pickoff-fit must be 0 to {} periods (got {})", PickoffSmoothing::kMaxHalfWidth_periods,
                                 pickoff_fit_periods));
  }
  c.pickoff_fit_periods = pickoff_fit_periods;
  constexpr unsigned kMostThreads = 256;
  if (threads > kMostThreads) throw UsageError(fmt::format("--threads must be 0 to {} (got {})", kMostThreads, threads));
  c.compensator_threads = threads;
  c.edge_fit_cache = edge_fit_cache;
  c.accuracy_mil = accuracy_mil;
}

void ProfileFlags::add(CLI::App& app) {
  app.add_option("--profile", paths,
                 "gyro profile (TOML) to use; repeatable, each matched to a gyro of the source by serial");
  app.add_option("--profile-dir", dir, "directory of gyro profiles: each gyro takes the newest with its serial");
}

void ProfileFlags::apply(session::SessionConfig& c) const {
  c.profile_paths = paths;
  c.profile_dir = dir;
}

void UsbFlags::add(CLI::App& app) {
  app.add_option("--usb-id", usb_id, "the card's USB VID:PID (hex)")->capture_default_str();
  app.add_option("--wait", wait_s, "usb: wait this long for a card to be plugged in (s)")->capture_default_str();
  app.add_option("--reconnect", reconnect_s,
                 "usb: after an unplug, wait this long for the card to come back (s; 0: end the session)")
      ->capture_default_str();
}

void UsbFlags::apply(session::SessionConfig& c) const {
  session::parse_usb_id(usb_id, "--usb-id", c.source.usb.vendor_id, c.source.usb.product_id);
  if (!(wait_s >= 0.0) || !(reconnect_s >= 0.0)) throw UsageError("--wait and --reconnect must be >= 0 s");
  c.source.usb.wait_s = wait_s;
  c.source.usb.reconnect_s = reconnect_s;
}

void MapFlags::add(CLI::App& app) {
  app.add_option("--map", map,
                 "PTU files: inputs to gyro signals, e.g. 1:A+,2:A-,3:B+,4:B-,5:P+ (G.A+ for gyro G); sigrok: channels "
                 "(name or index) to signals, e.g. XA:A,XB:B or 0:A,1:B,2:P (default: channels named A, B, P, G.A, ...)");
  app.add_option("--samplerate", samplerate, "sigrok devices: the sample rate, e.g. 24M, 12.5 MHz, 1000000 (default: the device's)");
}

void MapFlags::apply(session::SessionConfig& c) const {
  c.source.ptu_map = map;
  if (samplerate.empty()) return;
  try {
    c.source.samplerate_hz = session::parse_samplerate(samplerate);
  } catch (const std::exception& e) {
    throw UsageError(fmt::format("--samplerate: {}", e.what()));
  }
}

void RecordingFlags::add(CLI::App& app) {
  app.add_option("--fsync", fsync, "never | chunk (after every chunk: survives power loss, slower) | close")
      ->capture_default_str();
  app.add_option("--rotate-mb", rotate_mb, "start a new file after this many MB (0: never)")->capture_default_str();
  app.add_option("--rotate-s", rotate_s, "start a new file after this much card time (s, 0: never)")
      ->capture_default_str();
}

void RecordingFlags::apply(session::SessionConfig& c) const {
  if (fsync == "never") {
    c.recording.fsync = session::FsyncMode::never;
  } else if (fsync == "chunk") {
    c.recording.fsync = session::FsyncMode::chunk;
  } else if (fsync == "close") {
    c.recording.fsync = session::FsyncMode::close;
  } else {
    throw UsageError(fmt::format("--fsync must be never, chunk or close (got '{}')", fsync));
  }
  if (!(rotate_mb >= 0.0) || !(rotate_s >= 0.0)) throw UsageError("--rotate-mb and --rotate-s must be >= 0");
  c.recording.rotate_mb = rotate_mb;
  c.recording.rotate_s = rotate_s;
}

void parse_speed(const std::string& s, const std::string& flag, session::SourceConfig& source) {
  if (s == "max") {
    source.pacing = session::Pacing::max;
    return;
  }
  if (s == "realtime") {
    source.pacing = session::Pacing::paced;
    source.speed = 1.0;
    return;
  }
  try {
    std::size_t used = 0;
    const double f = std::stod(s, &used);
    if (used == s.size() && f > 0.0 && std::isfinite(f)) {
      source.pacing = session::Pacing::paced;
      source.speed = f;
      return;
    }
  } catch (const std::exception&) {
  }
  throw UsageError(fmt::format("{} must be max, realtime or a factor > 0 (got '{}')", flag, s));
}

}  // namespace rlgc::frontend
