// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include "rlgc/session/calibration_run.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/core/version.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

using calib::Score;

/// Keeps every turnaround window and dither-free angle sample of a session, per gyro.
class Capture final : public SessionObserver {
 public:
  Capture(std::string file, const CalibrationStatus& status) : file_(std::move(file)), status_(status) {}

  [[nodiscard]] std::string_view name() const override { return "calibration capture"; }
  void on_start(const SessionStart& start) override {
    captures.resize(start.gyros.size());
    for (std::size_t g = 0; g < start.gyros.size(); ++g) {
      calib::GyroCapture& c = captures[g];
      const GyroCompensatorConfig& cc = start.gyros[g].compensators.at(0);
      c.serial = start.gyros[g].serial;
      c.recording = file_;
      c.k_fringes_per_rad = cc.k_fringes_per_rad;
      c.dither_freq_hz = cc.dither_freq_hz;
      c.clock_hz = start.clock_hz;
      profiles.push_back(start.gyros[g].profile);
    }
  }
  void on_block(const EventBlock& block) override {
    for (const TurnaroundTruth& t : block.turnarounds) {
      if (t.gyro < captures.size()) captures[t.gyro].truth.push_back(t);
    }
  }
  void on_window(std::size_t compensator, std::size_t gyro, const TurnaroundWindow& w, std::uint32_t reversals,
                 std::uint64_t segment) override {
    if (compensator == 0) captures[gyro].add(w, reversals, segment);
  }
  void on_results(std::size_t compensator, std::span<const TurnaroundRecord> /*turns*/,
                  std::span<const AngleSample> angles) override {
    if (compensator != 0) return;
    for (const AngleSample& a : angles) captures[a.gyro].angles.push_back(a);
  }
  void on_snapshot(const SessionSnapshot& s) override {
    if (status_) status_("decoding " + file_, s.card_s, s.duration_s);
  }

  std::vector<calib::GyroCapture> captures;
  std::vector<calib::GyroProfile> profiles;

 private:
  std::string file_;
  const CalibrationStatus& status_;
};

struct Decoded {
  RecordingUse use;
  std::vector<calib::GyroCapture> captures;
  std::vector<calib::GyroProfile> profiles;
};

/// A recording opened for the capture (the gyros resolved, nothing read yet).
struct Opened {
  std::string file;
  std::unique_ptr<Session> session;
};

Opened open_for_capture(const std::string& file, const SessionConfig& base, int crossings) {
  SessionConfig c = base;
  c.source.spec = "replay:" + file;
  c.source.pacing = Pacing::max;
  c.duration_s = 0.0;
  c.recording.enabled = false;
  c.summarize = false;
  c.arw_refresh_s = 0.0;
  c.compensators = {CompensatorSpec{"capture", {}, crossings}};
  return Opened{file, std::make_unique<Session>(c)};
}

Decoded decode(Opened& opened, const CalibrationStatus& status, std::stop_token stop) {
  auto capture = std::make_shared<Capture>(opened.file, status);
  opened.session->subscribe(capture);
  const SessionSummary summary = opened.session->run(stop);
  Decoded d;
  d.use.file = opened.file;
  if (summary.file) {
    d.use.chunks_bad = summary.file->chunks_bad;
    d.use.problems = summary.file->problems;
    d.use.end_reason = summary.file->end_reason;
  }
  for (const calib::GyroCapture& g : capture->captures) d.use.data_s = std::max(d.use.data_s, g.extent().length_s());
  d.captures = std::move(capture->captures);
  // The sweep takes a time range of the truth as one stretch (calib::evaluate).
  for (calib::GyroCapture& g : d.captures) {
    const auto by_time = [](const TurnaroundTruth& a, const TurnaroundTruth& b) { return a.time_s < b.time_s; };
    if (!std::is_sorted(g.truth.begin(), g.truth.end(), by_time)) std::stable_sort(g.truth.begin(), g.truth.end(), by_time);
  }
  d.profiles = std::move(capture->profiles);
  return d;
}

std::string date_part(const std::string& date_utc) {
  // "2026-12-15T…" → "20261215"
  std::string d;
  for (const char ch : date_utc.substr(0, 10)) {
    if (ch != '-') d += ch;
  }
  return d;
}

/// Writes a new file (never one that exists: a profile is never edited in place).
std::string write_new(const std::filesystem::path& dir, const std::string& serial, const std::string& date,
                      const std::string& text) {
  const std::string name = calib::profile_file_name(serial, date);
  for (int n = 1;; ++n) {
    std::filesystem::path p = dir / name;
    if (n > 1) p.replace_filename(p.stem().string() + fmt::format("-{}", n) + p.extension().string());
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0 && errno == EEXIST) continue;
    if (fd < 0) throw SessionError(ErrorKind::io, fmt::format("output: cannot create '{}': {}", p.string(), std::strerror(errno)), "output");
    const ssize_t wrote = ::write(fd, text.data(), text.size());
    const bool ok = wrote == static_cast<ssize_t>(text.size()) && ::close(fd) == 0;
    if (!ok) throw SessionError(ErrorKind::io, fmt::format("output: writing '{}' failed", p.string()), "output");
    return p.string();
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.flush();
  if (!out) throw SessionError(ErrorKind::io, fmt::format("output: cannot write '{}': {}", path, std::strerror(errno)), "output");
}

nlohmann::json arw_json(const Score& s) {
  if (!s.ok) return {{"arw_deg_rth", nullptr}, {"why_not", s.why_not}};
  nlohmann::json j{{"arw_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.arw.arw)},
                   {"arw_lo_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.arw.lo)},
                   {"arw_hi_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.arw.hi)},
                   {"arw_se_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.arw.standard_error)},
                   {"turnarounds", s.turnarounds},
                   {"failed_fits", s.failed_fits},
                   {"data_s", s.data_s}};
  if (s.learned) {
    j["lockin_learned_dps"] = rad_per_s_to_deg_per_s(s.learned->lockin_rad_per_s);
    j["beta_learned_rad"] = s.learned->beta_rad;
  }
  if (s.truth) {
    j["rw_true_uncompensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(s.truth->rw_uncompensated_rad_per_rt_s);
    j["rw_true_compensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(s.truth->rw_compensated_rad_per_rt_s);
  }
  return j;
}

nlohmann::json candidate_json(const calib::Candidate& c) {
  return {{"estimator", std::string(to_string(c.kind))}, {"skip", c.skip}, {"fit", c.fit},
          {"forgetting", c.forgetting}, {"warmup", c.warmup}, {"label", c.label()}};
}

nlohmann::json row_json(const calib::ConfigResult& r) {
  nlohmann::json j = candidate_json(r.candidate);
  j["train"] = arw_json(r.train);
  j["test"] = arw_json(r.test);
  j["test_worse_than_train"] = r.test_worse;
  return j;
}

std::string cell(const Score& s, double v) { return s.ok ? fmt::format("{:.6g}", rad_per_rt_s_to_deg_per_rt_h(v)) : ""; }

}  // namespace

CalibrationOutcome run_calibration(const CalibrateConfig& config, const CalibrationStatus& status, std::stop_token stop) {
  if (const std::string why = config.grid.validate(); !why.empty()) throw SessionError(ErrorKind::config, why, "grid");
  if (config.recordings.empty()) throw SessionError(ErrorKind::config, "give at least one recording", "RECORDING");
  std::error_code ec;
  if (!std::filesystem::is_directory(config.output_dir, ec)) {
    throw SessionError(ErrorKind::config, fmt::format("output: '{}' is not a directory", config.output_dir), "output");
  }
  if (::access(config.output_dir.c_str(), W_OK) != 0) {
    throw SessionError(ErrorKind::config,
                       fmt::format("output: cannot write in '{}': {}", config.output_dir, std::strerror(errno)), "output");
  }
  CalibrationOutcome out;
  std::atomic<bool> stopped{false};
  const std::stop_callback on_stop(stop, [&] { stopped = true; });

  // 1. Open every recording (a file that is not one, a gyro that is not in any, say so at
  //    once), then decode each once.
  std::vector<Opened> opened;
  std::vector<std::string> carried;
  for (const std::string& file : config.recordings) {
    opened.push_back(open_for_capture(file, config.base, config.grid.max_window()));
    for (const ResolvedGyro& g : opened.back().session->start().gyros) {
      if (std::find(carried.begin(), carried.end(), g.serial) == carried.end()) carried.push_back(g.serial);
    }
  }
  if (config.gyro != "all" && std::find(carried.begin(), carried.end(), config.gyro) == carried.end()) {
    throw SessionError(ErrorKind::config,
                       fmt::format("gyro {} is not in the recordings (they carry: {})", config.gyro, fmt::join(carried, ", ")),
                       "gyro");
  }
  std::vector<Decoded> decoded;
  for (Opened& o : opened) {
    const std::string file = o.file;
    decoded.push_back(decode(o, status, stop));
    o.session.reset();
    out.recordings.push_back(decoded.back().use);
    const RecordingUse& u = decoded.back().use;
    if (u.chunks_bad > 0) {
      out.notes.push_back(fmt::format("{}: {} damaged chunk(s) skipped; calibrated on the {:.1f} s that read", file,
                                      u.chunks_bad, u.data_s));
    }
    if (stopped) break;
  }
  // 2. Which gyros, and their recordings.
  std::vector<std::string> serials;
  std::map<std::string, std::vector<const calib::GyroCapture*>> by_serial;
  std::map<std::string, calib::GyroProfile> base;
  for (const Decoded& d : decoded) {
    for (std::size_t g = 0; g < d.captures.size(); ++g) {
      const std::string& s = d.captures[g].serial;
      if (!by_serial.contains(s)) {
        serials.push_back(s);
        base[s] = d.profiles[g];
      }
      by_serial[s].push_back(&d.captures[g]);
    }
  }
  if (config.gyro != "all") serials = {config.gyro};
  // 3. Calibrate each.
  for (const std::string& serial : serials) {
    if (stopped) break;
    GyroCalibration gc;
    gc.serial = serial;
    gc.base = base[serial];
    const auto& recs = by_serial[serial];
    gc.simulated = std::all_of(recs.begin(), recs.end(), [](const calib::GyroCapture* c) { return !c->truth.empty(); });
    calib::CalibrationOptions o;
    o.grid = config.grid;
    o.train_fraction = config.train_fraction;
    o.jobs = config.jobs;
    o.baseline = calib::candidate_of(gc.base);
    try {
      gc.report = calib::calibrate(recs, o,
                                   [&](std::size_t done, std::size_t total) {
                                     if (status) status("sweeping " + serial, static_cast<double>(done), static_cast<double>(total));
                                   },
                                   &stopped);
    } catch (const std::invalid_argument& e) {
      throw SessionError(ErrorKind::config, e.what());
    }
    out.gyros.push_back(std::move(gc));
  }
  out.complete = !stopped && std::all_of(out.gyros.begin(), out.gyros.end(),
                                          [](const GyroCalibration& g) { return g.report.complete; });
  // 4. A profile per gyro (only from a complete calibration), and the reports.
  if (out.complete) {
    for (GyroCalibration& g : out.gyros) {
      if (!g.report.chosen) continue;
      const calib::GyroProfile p =
          calib::calibrated_profile(g.base, g.report, config.date_utc, std::string(kSoftwareVersion));
      g.profile_path = write_new(config.output_dir, g.serial, date_part(config.date_utc), calib::to_toml(p));
    }
  }
  const std::filesystem::path dir(config.output_dir);
  out.json_path = (dir / "calib-report.json").string();
  out.csv_path = (dir / "calib-report.csv").string();
  out.markdown_path = (dir / "calib-report.md").string();
  write_text(out.json_path, calibration_json(config, out).dump(2) + "\n");
  write_text(out.csv_path, calibration_csv(out));
  write_text(out.markdown_path, calibration_markdown(config, out));
  return out;
}

CheckOutcome check_recording(const std::string& profile_path, const std::string& recording, SessionConfig base) {
  calib::LoadedProfile lp;
  try {
    lp = calib::load_profile(profile_path);
  } catch (const calib::ProfileError& e) {
    throw SessionError(ErrorKind::config, std::string("profile ") + e.what(), "profile");
  }
  base.profile_paths = {profile_path};
  const calib::Candidate settings = calib::candidate_of(lp.profile);
  Opened opened = open_for_capture(recording, base, std::max(settings.skip + settings.fit, 2 * settings.paper_points));
  const Decoded d = decode(opened, {}, {});
  for (const calib::GyroCapture& c : d.captures) {
    if (c.serial == lp.profile.gyro.serial) return CheckOutcome{c.serial, calib::check_profile(lp.profile, c)};
  }
  throw SessionError(ErrorKind::config, fmt::format("gyro {} is not in {}", lp.profile.gyro.serial, recording), "profile");
}

nlohmann::json calibration_json(const CalibrateConfig& config, const CalibrationOutcome& out) {
  nlohmann::json j;
  j["software"] = std::string(kSoftwareVersion);
  j["date_utc"] = config.date_utc;
  j["grid"] = config.grid.describe();
  j["train_fraction"] = config.train_fraction;
  j["complete"] = out.complete;
  j["recordings"] = nlohmann::json::array();
  for (const RecordingUse& u : out.recordings) {
    j["recordings"].push_back({{"file", u.file}, {"data_s", u.data_s}, {"chunks_bad", u.chunks_bad},
                               {"problems", u.problems}, {"end", u.end_reason}});
  }
  j["notes"] = out.notes;
  j["gyros"] = nlohmann::json::array();
  for (const GyroCalibration& g : out.gyros) {
    const calib::CalibrationReport& r = g.report;
    nlohmann::json gj{{"serial", g.serial},
                      {"method", r.method},
                      {"train_s", r.train_s},
                      {"test_s", r.test_s},
                      {"gap_s", r.gap_s},
                      {"complete", r.complete},
                      {"simulated", g.simulated},
                      {"windows_done", r.windows_done},
                      {"windows_total", r.windows_total},
                      {"k_fringes_per_rad", g.base.effective_k_fringes_per_rad()},
                      {"k_source", std::string(calib::to_string(g.base.effective_k_source()))},
                      {"profile", g.profile_path.empty() ? nlohmann::json() : nlohmann::json(g.profile_path)},
                      {"baseline", row_json(r.baseline)},
                      {"uncompensated", {{"train", arw_json(r.uncompensated_train)}, {"test", arw_json(r.uncompensated_test)}}},
                      {"flags", r.flags}};
    gj["chosen"] = r.chosen ? row_json(r.rows[*r.chosen]) : nlohmann::json();
    if (r.lockin.ok) {
      nlohmann::json blocks = nlohmann::json::array();
      for (const calib::LockinBlock& b : r.lockin.blocks) {
        blocks.push_back({{"t_s", b.t_mid_s}, {"lockin_dps", rad_per_s_to_deg_per_s(b.lockin_rad_per_s)}, {"beta_rad", b.beta_rad}});
      }
      gj["lockin"] = {{"lockin_dps", rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s)},
                      {"lockin_sigma_dps", rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s)},
                      {"beta_rad", r.lockin.beta_rad},
                      {"beta_sigma_rad", r.lockin.beta_sigma_rad},
                      {"turnarounds", r.lockin.turnarounds},
                      {"lockin_drift_per_h", r.lockin.lockin_drift_per_h},
                      {"lockin_drift_sigma_per_h", r.lockin.lockin_drift_sigma_per_h},
                      {"beta_drift_rad_per_h", r.lockin.beta_drift_rad_per_h},
                      {"beta_drift_sigma_rad_per_h", r.lockin.beta_drift_sigma_rad_per_h},
                      {"blocks", blocks}};
    } else {
      gj["lockin"] = {{"why_not", r.lockin.why_not.empty() ? "not identified" : r.lockin.why_not}};
    }
    if (r.dither.ok) {
      gj["dither"] = {{"freq_hz", r.dither.freq_hz},
                      {"freq_sigma_hz", r.dither.freq_sigma_hz},
                      {"nominal_freq_hz", g.base.effective_dither_freq_hz()},
                      {"peak_rate_deg_per_s", rad_per_s_to_deg_per_s(r.dither.peak_rate_rad_per_s)},
                      {"peak_rate_sigma_deg_per_s", rad_per_s_to_deg_per_s(r.dither.peak_rate_sigma_rad_per_s)},
                      {"peak_rate_spread_rel", r.dither.peak_rate_spread_rel}};
    }
    gj["folds"] = nlohmann::json::array();
    for (const calib::Fold& f : r.folds) {
      gj["folds"].push_back({{"held_out", f.held_out}, {"chosen", row_json(r.rows[f.chosen])["label"]}, {"test", arw_json(f.test)}});
    }
    gj["rows"] = nlohmann::json::array();
    for (const calib::ConfigResult& row : r.rows) gj["rows"].push_back(row_json(row));
    j["gyros"].push_back(gj);
  }
  return j;
}

std::string calibration_csv(const CalibrationOutcome& out) {
  std::string s =
      "serial,estimator,skip,fit,forgetting,chosen,train_arw_deg_rth,train_lo_deg_rth,train_hi_deg_rth,"
      "test_arw_deg_rth,test_lo_deg_rth,test_hi_deg_rth,test_worse_than_train,failed_fits,turnarounds,"
      "lockin_learned_dps,beta_learned_rad,train_rw_true_deg_rth,test_rw_true_deg_rth\n";
  for (const GyroCalibration& g : out.gyros) {
    for (std::size_t i = 0; i < g.report.rows.size(); ++i) {
      const calib::ConfigResult& r = g.report.rows[i];
      const calib::Candidate& c = r.candidate;
      const Score& tr = r.train;
      const Score& te = r.test;
      s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", g.serial, to_string(c.kind), c.skip,
                       c.fit, c.forgetting, g.report.chosen == i ? 1 : 0, cell(tr, tr.arw.arw), cell(tr, tr.arw.lo),
                       cell(tr, tr.arw.hi), cell(te, te.arw.arw), cell(te, te.arw.lo), cell(te, te.arw.hi),
                       r.test_worse ? 1 : 0, tr.failed_fits, tr.turnarounds,
                       tr.learned ? fmt::format("{:.6g}", rad_per_s_to_deg_per_s(tr.learned->lockin_rad_per_s)) : "",
                       tr.learned ? fmt::format("{:.6g}", tr.learned->beta_rad) : "",
                       tr.truth ? fmt::format("{:.6g}", rad_per_rt_s_to_deg_per_rt_h(tr.truth->rw_compensated_rad_per_rt_s)) : "",
                       te.truth ? fmt::format("{:.6g}", rad_per_rt_s_to_deg_per_rt_h(te.truth->rw_compensated_rad_per_rt_s)) : "");
    }
  }
  return s;
}

std::string calibration_markdown(const CalibrateConfig& config, const CalibrationOutcome& out) {
  auto deg = [](const Score& s, double v) {
    return s.ok ? fmt::format("{:.3g}", rad_per_rt_s_to_deg_per_rt_h(v)) : std::string("n/a");
  };
  std::string md = "# Calibration report\n\n";
  md += fmt::format("Written by {} on {}. Grid: {}. {}\n\n", kSoftwareVersion, config.date_utc, config.grid.describe(),
                    out.complete ? "Complete." : "**Stopped before the end: the rows so far; no profile was written.**");
  md += "| recording | data (s) | damaged chunks | end |\n|---|---|---|---|\n";
  for (const RecordingUse& u : out.recordings) {
    md += fmt::format("| {} | {:.1f} | {} | {} |\n", u.file, u.data_s, u.chunks_bad, u.end_reason);
  }
  for (const std::string& n : out.notes) md += fmt::format("\n- {}", n);
  for (const GyroCalibration& g : out.gyros) {
    const calib::CalibrationReport& r = g.report;
    md += fmt::format("\n\n## Gyro {}\n\n", g.serial);
    md += fmt::format("{}: {:.1f} s to train, {:.1f} s to test. K = {:.1f} fringes/rad ({}). Scores: the Allan ARW of the "
                      "compensated dither-free angle, τ^-½ fitted over 0.1–10 s, with its 95 % interval, in deg/√h.\n\n",
                      r.method, r.train_s, r.test_s, g.base.effective_k_fringes_per_rad(),
                      calib::to_string(g.base.effective_k_source()));
    if (r.chosen) {
      const calib::ConfigResult& c = r.rows[*r.chosen];
      md += "| | setting | train ARW | test ARW (95 %) |" + std::string(g.simulated ? " true RW test |" : "") + "\n";
      md += std::string("|---|---|---|---|") + (g.simulated ? "---|" : "") + "\n";
      auto line = [&](const char* what, const calib::ConfigResult& row) {
        md += fmt::format("| {} | {} | {} | {} ({}–{}) |{}\n", what, row.candidate.label(), deg(row.train, row.train.arw.arw),
                          deg(row.test, row.test.arw.arw), deg(row.test, row.test.arw.lo), deg(row.test, row.test.arw.hi),
                          g.simulated ? fmt::format(" {} |", row.test.truth ? fmt::format("{:.3g}", rad_per_rt_s_to_deg_per_rt_h(
                                                                                     row.test.truth->rw_compensated_rad_per_rt_s))
                                                                          : std::string("n/a"))
                                      : "");
      };
      line("**chosen**", c);
      line("current", r.baseline);
      md += fmt::format("| uncompensated | — | {} | {} ({}–{}) |{}\n", deg(r.uncompensated_train, r.uncompensated_train.arw.arw),
                        deg(r.uncompensated_test, r.uncompensated_test.arw.arw),
                        deg(r.uncompensated_test, r.uncompensated_test.arw.lo),
                        deg(r.uncompensated_test, r.uncompensated_test.arw.hi), g.simulated ? " |" : "");
    }
    if (r.lockin.ok) {
      md += fmt::format("\nLock-in: Ω_L = {:.5f} ± {:.5f} deg/s, β = {:.4f} ± {:.4f} rad (1σ, {} turnarounds); drift "
                        "{:+.2f} ± {:.2f} % per hour in Ω_L, {:+.3f} ± {:.3f} rad per hour in β.\n",
                        rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s), rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s),
                        r.lockin.beta_rad, r.lockin.beta_sigma_rad, r.lockin.turnarounds, 100.0 * r.lockin.lockin_drift_per_h,
                        100.0 * r.lockin.lockin_drift_sigma_per_h, r.lockin.beta_drift_rad_per_h,
                        r.lockin.beta_drift_sigma_rad_per_h);
    }
    if (r.dither.ok) {
      md += fmt::format("\nDither, from the edges: {:.4f} ± {:.4f} Hz (nominal {:g} Hz), peak rate {:.2f} deg/s "
                        "(turnaround-to-turnaround spread {:.1f} %).\n",
                        r.dither.freq_hz, r.dither.freq_sigma_hz, g.base.effective_dither_freq_hz(),
                        rad_per_s_to_deg_per_s(r.dither.peak_rate_rad_per_s), 100.0 * r.dither.peak_rate_spread_rel);
    }
    for (const calib::Fold& f : r.folds) {
      md += fmt::format("\n- held out {}: chose {}, test ARW {}", f.held_out, r.rows[f.chosen].candidate.label(),
                        deg(f.test, f.test.arw.arw));
    }
    // The training ARW over skip × fit, one table per estimator.
    for (const EstimatorKind kind : config.grid.kinds) {
      md += fmt::format("\n\n### Training ARW, {} (deg/√h ×1e-4; **chosen**)\n\n| skip \\ fit |", to_string(kind));
      for (const int f : config.grid.fits) md += fmt::format(" {} |", f);
      md += "\n|---|";
      for (std::size_t i = 0; i < config.grid.fits.size(); ++i) md += "---|";
      for (const int skip : config.grid.skips) {
        md += fmt::format("\n| {} |", skip);
        for (const int fit : config.grid.fits) {
          std::string v = " |";
          for (std::size_t i = 0; i < r.rows.size(); ++i) {
            const calib::Candidate& c = r.rows[i].candidate;
            if (c.kind != kind || c.skip != skip || c.fit != fit || c.forgetting != r.baseline.candidate.forgetting) continue;
            const Score& s = r.rows[i].train;
            const std::string x = s.ok ? fmt::format("{:.2f}", 1e4 * rad_per_rt_s_to_deg_per_rt_h(s.arw.arw)) : "—";
            const bool chosen = r.chosen && r.rows[*r.chosen].candidate.kind == kind && r.rows[*r.chosen].candidate.skip == skip &&
                                r.rows[*r.chosen].candidate.fit == fit;
            v = chosen ? fmt::format(" **{}** |", x) : fmt::format(" {} |", x);
          }
          md += v;
        }
      }
    }
    if (!r.flags.empty()) {
      md += "\n\n### Worth a look\n";
      for (const std::string& f : r.flags) md += "\n- " + f;
    }
    md += g.profile_path.empty() ? "\n\nNo profile written.\n" : fmt::format("\n\nProfile: `{}`.\n", g.profile_path);
  }
  return md;
}

}  // namespace rlgc::session
