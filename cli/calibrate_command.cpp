// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc calibrate: each gyro's estimator, window and lock-in constants from its recordings,
// validated on held-out data, written as a new profile; --check: does it still match?
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "rlgc/frontend/flags.hpp"
#include "live_view.hpp"
#include "render.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/session/calibration_run.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/source_spec.hpp"
#include "stop_signal.hpp"

namespace rlgc::cli {
namespace {

using namespace rlgc::frontend;

constexpr int kStoppedStatus = 130;  // as a shell reports a command ended by SIGINT

struct CalibrateOptions {
  std::vector<std::string> recordings;
  std::string gyro = "all";
  std::string output_dir = ".";
  unsigned jobs = std::max(1U, std::thread::hardware_concurrency());
  std::string grid;
  double train_fraction = 0.6;
  std::string check_profile;
  // A live source, recorded first.
  std::string source;
  double duration_s = 0.0;
  GyroFlags gyro_flags;
  SimFlags sim;
  ProfileFlags profiles;
  MapFlags map;
  UsbFlags usb;
};

/// The calibration's date: now, or SOURCE_DATE_EPOCH (reproducible runs).
std::string date_utc() {
  std::time_t t = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) t = static_cast<std::time_t>(std::strtoll(epoch, nullptr, 10));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string deg(const calib::Score& s, double v) {
  return s.ok ? fmt::format("{:.4g}", rad_per_rt_s_to_deg_per_rt_h(v)) : "n/a (" + s.why_not + ")";
}

std::string arw_line(const calib::ConfigResult& r) {
  return fmt::format("train {}, test {} ({}–{}) deg/√h", deg(r.train, r.train.arw.arw), deg(r.test, r.test.arw.arw),
                     deg(r.test, r.test.arw.lo), deg(r.test, r.test.arw.hi));
}

/// Progress on stderr: in place on a terminal, a line per stage in a log.
class Status {
 public:
  Status() : tty_(isatty(fileno(stderr)) != 0) {}
  ~Status() { clear(); }
  Status(const Status&) = delete;
  Status& operator=(const Status&) = delete;
  void operator()(const std::string& what, double done, double total) {
    if (tty_) {
      fmt::print(stderr, "\r\033[K{} {:.0f}/{:.0f}", what, done, total);
      shown_ = true;
    } else if (what != last_) {
      fmt::print(stderr, "rlgc: {}\n", what);
    }
    last_ = what;
  }
  void clear() {
    if (shown_) fmt::print(stderr, "\r\033[K");
    shown_ = false;
  }

 private:
  bool tty_;
  bool shown_ = false;
  std::string last_;
};

session::SessionConfig base_config(const CalibrateOptions& o) {
  session::SessionConfig c;
  o.gyro_flags.apply(c);
  o.profiles.apply(c);
  o.map.apply(c);
  return c;
}

/// A live source: recorded into the output directory first, so every profile has a
/// recording behind it.
std::string record_first(const CalibrateOptions& o, const StopOnSignal& stop) {
  if (!(o.duration_s > 0.0)) throw UsageError("--duration must be > 0 s with --source: the card time to record");
  session::SessionConfig c = base_config(o);
  c.source.spec = o.source;
  const session::SourceSpec spec = session::parse_source_spec(o.source);
  if (spec.kind == session::SourceSpec::Kind::file) throw UsageError("--source: give a file as RECORDING instead");
  if (const std::string flag = o.sim.first_given(); !flag.empty() && spec.kind == session::SourceSpec::Kind::usb) {
    throw UsageError(fmt::format("{} describes the virtual gyro; it applies to --source sim only", flag));
  }
  o.sim.apply(c, o.gyro_flags);
  o.usb.apply(c);
  c.source.pacing = spec.kind == session::SourceSpec::Kind::sim ? session::Pacing::max : session::Pacing::automatic;
  c.duration_s = o.duration_s;
  c.arw_refresh_s = 0.0;
  c.recording.enabled = true;
  const std::string who = spec.kind == session::SourceSpec::Kind::sim      ? std::string("sim")
                          : spec.kind == session::SourceSpec::Kind::sigrok ? "sigrok-" + spec.sigrok.substr(0, spec.sigrok.find(':'))
                          : spec.serial.empty()                            ? std::string("usb")
                                                                           : spec.serial;
  const std::string name = fmt::format("calib-{}-{}.rlg", who, date_utc());
  std::error_code made;
  std::filesystem::create_directories(o.output_dir, made);
  if (made) throw UsageError(fmt::format("--output: cannot create '{}': {}", o.output_dir, made.message()));
  c.recording.path = (std::filesystem::path(o.output_dir) / name).string();
  for (char& ch : c.recording.path) {
    if (ch == ':') ch = '-';
  }
  session::Session s(c);
  print_notes(s.start());
  fmt::print("recording     {} for {:g} s into {}\n", s.start().description, o.duration_s, c.recording.path);
  s.subscribe(std::make_shared<ProgressView>("recording"));
  const session::SessionSummary r = s.run(stop.token());
  if (r.recording && !r.recording->error.empty()) throw std::runtime_error("--output: " + r.recording->error);
  if (stop.fired()) throw ExitStatus{kStoppedStatus};
  return c.recording.path;
}

void run_check(const CalibrateOptions& o) {
  if (o.recordings.size() != 1) throw UsageError("--check takes one RECORDING");
  const session::CheckOutcome r = session::check_recording(o.check_profile, o.recordings[0], base_config(o));
  fmt::print("check         gyro {} in {} against {}\n", r.serial, o.recordings[0], o.check_profile);
  for (const calib::CheckItem& i : r.result.items) {
    fmt::print("{:<13} {}: {}\n", i.name, !i.compared ? "shown" : i.pass ? "matches" : "DOES NOT MATCH", i.detail);
  }
  fmt::print("result        {}\n", r.result.pass ? "the gyro still matches its profile"
                                                  : "the gyro no longer matches its profile: recalibrate "
                                                    "(docs/calibration.md, 'When the check fails')");
  if (!r.result.pass) throw ExitStatus{1};
}

void run_calibrate(CalibrateOptions& o) {
  if (!o.check_profile.empty()) return run_check(o);
  const StopOnSignal stop;
  if (!o.source.empty()) {
    if (!o.recordings.empty()) throw UsageError("give RECORDING files or --source, not both");
    o.recordings.push_back(record_first(o, stop));
  }
  if (o.recordings.empty()) throw UsageError("give RECORDING files (or --source with --duration to record first)");
  if (o.jobs < 1) throw UsageError("--jobs must be >= 1");
  session::CalibrateConfig c;
  c.recordings = o.recordings;
  c.base = base_config(o);
  c.gyro = o.gyro;
  try {
    c.grid = calib::Grid::parse(o.grid);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("--{}", e.what()));
  }
  if (!(o.train_fraction > 0.0 && o.train_fraction < 1.0)) {
    throw UsageError(fmt::format("--train must be in (0, 1) (got {})", o.train_fraction));
  }
  c.train_fraction = o.train_fraction;
  c.jobs = o.jobs;
  c.output_dir = o.output_dir;
  c.date_utc = date_utc();
  Status status;
  const session::CalibrationOutcome out =
      session::run_calibration(c, [&](const std::string& what, double done, double total) { status(what, done, total); },
                               stop.token());
  status.clear();
  for (const std::string& n : out.notes) fmt::print("note          {}\n", n);
  for (const session::GyroCalibration& g : out.gyros) {
    const calib::CalibrationReport& r = g.report;
    fmt::print("gyro          {}: {:.1f} s to train, {:.1f} s to test ({})\n", g.serial, r.train_s, r.test_s, r.method);
    if (r.chosen) {
      const calib::ConfigResult& best = r.rows[*r.chosen];
      fmt::print("chosen        {}: {}\n", best.candidate.label(), arw_line(best));
      fmt::print("current       {}: {}\n", r.baseline.candidate.label(), arw_line(r.baseline));
      fmt::print("uncompensated train {}, test {} deg/√h\n", deg(r.uncompensated_train, r.uncompensated_train.arw.arw),
                 deg(r.uncompensated_test, r.uncompensated_test.arw.arw));
      if (g.simulated && best.test.truth && r.baseline.test.truth) {
        fmt::print("truth         random walk on the test part: chosen {:.4g}, current {:.4g}, uncompensated {:.4g} deg/√h\n",
                   rad_per_rt_s_to_deg_per_rt_h(best.test.truth->rw_compensated_rad_per_rt_s),
                   rad_per_rt_s_to_deg_per_rt_h(r.baseline.test.truth->rw_compensated_rad_per_rt_s),
                   rad_per_rt_s_to_deg_per_rt_h(best.test.truth->rw_uncompensated_rad_per_rt_s));
      }
    } else {
      fmt::print("chosen        none ({} of {} settings swept)\n", r.windows_done, r.windows_total);
    }
    if (r.lockin.ok) {
      fmt::print("lock-in       Ω_L {:.5f} ± {:.5f} deg/s, β {:.4f} ± {:.4f} rad\n",
                 rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s), rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s),
                 r.lockin.beta_rad, r.lockin.beta_sigma_rad);
    }
    if (r.dither.ok) {
      fmt::print("dither        {:.4f} ± {:.4f} Hz (nominal {:g}), peak rate {:.2f} deg/s\n", r.dither.freq_hz,
                 r.dither.freq_sigma_hz, g.base.effective_dither_freq_hz(), rad_per_s_to_deg_per_s(r.dither.peak_rate_rad_per_s));
    }
    for (const std::string& f : r.flags) fmt::print("look at       {}\n", f);
    if (!g.profile_path.empty()) fmt::print("profile       {}\n", g.profile_path);
  }
  fmt::print("report        {}, {}, {}\n", out.json_path, out.csv_path, out.markdown_path);
  if (!out.complete) {
    fmt::print("stopped       before the end: the report holds the settings swept so far; no profile written\n");
    throw ExitStatus{kStoppedStatus};
  }
}

}  // namespace

void register_calibrate(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Calibrate each gyro's estimator, window and lock-in constants on held-out data; write its profile");
  sub->add_option("RECORDING", o->recordings, "recordings (.rlg) or PTU files of the gyro(s); several: leave one out");
  sub->add_option("--gyro", o->gyro, "the gyro to calibrate (its serial) or all")->capture_default_str();
  sub->add_option("--output", o->output_dir, "directory for the profiles (SERIAL-YYYYMMDD.toml) and calib-report.*")
      ->capture_default_str();
  sub->add_option("--jobs", o->jobs, "threads for the sweep (default: every core)")->capture_default_str();
  sub->add_option("--grid", o->grid,
                  "what to sweep, e.g. skip=0-4,fit=5-24,estimator=joint+model,forgetting=0.999+0.9995+0.9998+0.9999 "
                  "(the default; give any subset)");
  sub->add_option("--train", o->train_fraction, "fraction of a recording to train on; the rest, after a gap, tests")
      ->capture_default_str();
  sub->add_option("--check", o->check_profile,
                  "PROFILE: exit 0 if the gyro in RECORDING still matches it (ARW, Ω_L, β), else 1");
  sub->add_option("--source", o->source, "record this live source first (sim | usb[:SERIAL]), for --duration");
  sub->add_option("--duration", o->duration_s, "with --source: card time to record (s)");
  o->gyro_flags.add(*sub);
  o->profiles.add(*sub);
  o->map.add(*sub);
  o->sim.add(*sub);
  o->usb.add(*sub);
  sub->callback([o] { run_calibrate(*o); });
}

}  // namespace rlgc::cli
