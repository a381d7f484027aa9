// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc allan: Allan deviation of a user's own series, for gyro data from anywhere.
#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/core/analysis/allan.hpp"

namespace rlgc::cli {
namespace {

struct AllanOptions {
  std::string file;
  double rate_hz = 0.0;
  std::string data = "rate";
  std::string taus = "octave";
  int column = 1;
  char delimiter = ',';
  std::string json_path;
};

/// Reads one value per line, or column `column` (1-based) of a delimited file. Lines that
/// are empty or start with '#' are skipped; a first line that does not parse is a header.
std::vector<double> read_series(const AllanOptions& o) {
  std::ifstream in(o.file);
  if (!in) throw UsageError(fmt::format("cannot read '{}': {}", o.file, std::strerror(errno)));
  std::vector<double> values;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::string field;
    std::stringstream ss(line);
    for (int c = 1; c <= o.column; ++c) {
      if (!std::getline(ss, field, o.delimiter)) {
        throw UsageError(fmt::format("{}:{}: no column {} (--column)", o.file, line_no, o.column));
      }
    }
    const auto first = field.find_first_not_of(" \t");
    const auto last = field.find_last_not_of(" \t");
    const std::string trimmed = first == std::string::npos ? "" : field.substr(first, last - first + 1);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), v);
    if (ec != std::errc() || ptr != trimmed.data() + trimmed.size() || !std::isfinite(v)) {
      if (values.empty() && line_no == 1) continue;  // a header line
      throw UsageError(fmt::format("{}:{}: '{}' is not a number", o.file, line_no, trimmed));
    }
    values.push_back(v);
  }
  return values;
}

/// "1 value is", "2 values are": for the too-short errors.
std::string values_are(std::size_t n) { return fmt::format("{} {}", n, n == 1 ? "value is" : "values are"); }

std::vector<std::size_t> factors(const AllanOptions& o, std::size_t n_phase, double tau0) {
  if (o.taus == "octave") return octave_factors(n_phase);
  if (o.taus == "decade") return decade_factors(n_phase);
  std::vector<double> taus;
  std::stringstream ss(o.taus);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double t = 0.0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), t);
    if (ec != std::errc() || ptr != item.data() + item.size() || !(t > 0.0)) {
      throw UsageError(fmt::format("--taus: '{}' is not a positive time in seconds", item));
    }
    taus.push_back(t);
  }
  auto f = factors_for_taus(taus, tau0, n_phase);
  if (f.empty()) throw UsageError("--taus: every τ is longer than the data allows");
  return f;
}

void run_allan(AllanOptions& o) {
  if (!(o.rate_hz > 0.0) || !std::isfinite(o.rate_hz)) {
    throw UsageError(fmt::format("--rate must be > 0 Hz (got {})", o.rate_hz));
  }
  if (o.data != "rate" && o.data != "angle") {
    throw UsageError(fmt::format("--data must be rate or angle (got '{}')", o.data));
  }
  if (o.column < 1) throw UsageError("--column must be >= 1");
  auto json = open_json("--json", o.json_path);
  const std::vector<double> values = read_series(o);
  const double tau0 = 1.0 / o.rate_hz;
  const std::vector<double> phase = o.data == "rate" ? phase_from_frequency(values, tau0) : values;
  if (phase.size() < 3) {
    // Two phase points give one first difference; ADEV needs a second difference: 3 points
    // (2 rate samples).
    throw UsageError(fmt::format("{}: {} too few for an Allan deviation (at least {} {} samples)", o.file,
                                 values_are(values.size()), o.data == "rate" ? 2 : 3, o.data));
  }
  const auto curve = allan_deviation(phase, tau0, factors(o, phase.size(), tau0));
  if (curve.empty()) {
    // The octave and decade series start at τ0 and need 4 phase points for it.
    throw UsageError(fmt::format("{}: {} too few for any τ of --taus {} (at least 4 phase points: {} {} samples)",
                                 o.file, values_are(values.size()), o.taus, o.data == "rate" ? 3 : 4, o.data));
  }
  const NoiseTerms noise = fit_noise_terms(curve);

  fmt::print("{} values at {} Hz ({} data), {:.6g} s\n", values.size(), o.rate_hz, o.data,
             static_cast<double>(values.size()) * tau0);
  fmt::print("{:>12} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>8}\n", "tau_s", "adev", "oadev",
             "mdev", "hdev", "ohdev", "tdev", "oadev_lo", "oadev_hi", "edf");
  nlohmann::json j{{"file", o.file}, {"rate_hz", o.rate_hz}, {"data", o.data}, {"values", values.size()}};
  for (const char* key : {"tau_s", "adev", "oadev", "mdev", "hdev", "ohdev", "tdev", "oadev_lo", "oadev_hi", "edf"}) {
    j[key] = nlohmann::json::array();
  }
  // MDEV, HDEV and TDEV need 3m + 1 samples: n/a (null) for the longest τ of a short series.
  auto cell = [](bool have, double v) { return have ? fmt::format("{:14.6e}", v) : fmt::format("{:>14}", "n/a"); };
  auto value = [](bool have, double v) { return have ? nlohmann::json(v) : nlohmann::json(nullptr); };
  for (const AllanPoint& p : curve) {
    const bool t = phase.size() >= 3 * p.m + 1;
    fmt::print("{:12.6g} {:14.6e} {:14.6e} {} {} {} {} {:14.6e} {:14.6e} {:8.1f}\n", p.tau_s, p.adev, p.oadev,
               cell(t, p.mdev), cell(t, p.hdev), cell(t, p.ohdev), cell(t, p.tdev), p.oadev_lo, p.oadev_hi, p.edf);
    j["tau_s"].push_back(p.tau_s);
    j["adev"].push_back(p.adev);
    j["oadev"].push_back(p.oadev);
    j["mdev"].push_back(value(t, p.mdev));
    j["hdev"].push_back(value(t, p.hdev));
    j["ohdev"].push_back(value(t, p.ohdev));
    j["tdev"].push_back(value(t, p.tdev));
    j["oadev_lo"].push_back(p.oadev_lo);
    j["oadev_hi"].push_back(p.oadev_hi);
    j["edf"].push_back(p.edf);
  }
  // A term the fit could not give is null in the JSON with its reason under "not_measured",
  // and "n/a (reason)" in the text, never a 0.
  const std::string no_fit =
      curve.size() < 3  ? "fewer than 3 τ to fit the noise terms to"
      : !noise.described ? noise.misfit_reason()
                         : "the fit found no white-rate (τ^-½) term";
  const bool reaches_1s = curve.front().tau_s <= 1.0 && curve.back().tau_s >= 1.0;
  auto term = [&](const char* key, bool have, double v, const std::string& why_not) {
    if (have) {
      j[key] = v;
      return fmt::format("{:.6g}", v);
    }
    j[key] = nullptr;
    j["not_measured"][key] = why_not;
    return fmt::format("n/a ({})", why_not);
  };
  const std::string arw = term("arw", noise.ok, noise.arw, no_fit);
  const bool interval = noise.ok && noise.arw_hi > 0.0 && std::isfinite(noise.arw_hi);
  const std::string no_interval = !noise.ok                      ? no_fit
                                  : std::isinf(noise.arw_hi) ? "no finite 95 % bound: the fit leaves its τ^-½ term too uncertain"
                                                             : "the fit gave no variance for its τ^-½ term";
  const std::string arw_lo = term("arw_lo", interval, noise.arw_lo, no_interval);
  const std::string arw_hi = term("arw_hi", interval, noise.arw_hi, no_interval);
  const std::string sigma = term("sigma_at_1s", noise.ok && reaches_1s, noise.sigma_at_1s,
                                 noise.ok ? "the curve does not reach τ = 1 s" : no_fit);
  const std::string q = term("quantization", noise.ok, noise.quantization, no_fit);
  const std::string bias = term("bias_instability", noise.ok, noise.bias_instability, no_fit);
  if (noise.ok) {
    fmt::print("noise fit: white-rate term N = {} (rate·√s; 95 %: {}–{}), σ(1 s) = {}, white-angle Q = {}, bias "
               "instability = {} (in the input's rate units)\n",
               arw, interval ? arw_lo : "n/a", interval ? arw_hi : ("n/a (" + no_interval + ")"), sigma, q, bias);
  } else {
    fmt::print("noise fit: n/a ({})\n", no_fit);
  }
  if (json) json->write(j);
}

}  // namespace

void register_allan(CLI::App& app) {
  auto o = std::make_shared<AllanOptions>();
  CLI::App* sub = app.add_subcommand(
      "allan", "Allan deviation family of a series: ADEV, overlapping ADEV with 95 % bounds, MDEV, HDEV (and overlapping), TDEV");
  sub->add_option("FILE", o->file, "one value per line, or a delimited file (see --column)")->required();
  sub->add_option("--rate", o->rate_hz, "sample rate of the series (Hz)")->required();
  sub->add_option("--data", o->data,
                  "rate: rate samples (e.g. deg/h), deviations in the same unit | angle: angle "
                  "samples (e.g. deg), deviations in that unit per second")
      ->capture_default_str();
  sub->add_option("--taus", o->taus, "octave | decade | a list of τ in seconds, e.g. 0.1,1,10")
      ->capture_default_str();
  sub->add_option("--column", o->column, "1-based column of a delimited file")->capture_default_str();
  sub->add_option("--delimiter", o->delimiter, "column delimiter")->capture_default_str();
  sub->add_option("--json", o->json_path, "also write the curve as JSON to this file");
  sub->callback([o] { run_allan(*o); });
}

}  // namespace rlgc::cli
