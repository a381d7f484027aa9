// SPDX-License-Identifier: GPL-3.0-or-later
// `rlgc turnarounds FILE`: the turnaround table a session kept in its recording, for any span
// of card time — a summary per gyro, and the rows as CSV.
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/session/csv_export.hpp"
#include "rlgc/session/turnaround_table.hpp"

namespace rlgc::cli {
namespace {

struct TurnaroundsOptions {
  std::string file;
  double from_s = 0.0;
  double to_s = std::numeric_limits<double>::infinity();
  int gyro = -1;
  std::string csv_path;
  std::string json_path;
};

std::string seconds_or_end(double s) { return std::isfinite(s) ? fmt::format("{:g} s", s) : std::string("the end"); }

void run_turnarounds(const TurnaroundsOptions& o) {
  auto json = open_json("--json", o.json_path);
  std::ofstream csv;
  if (!o.csv_path.empty()) {
    csv.open(o.csv_path, std::ios::trunc);
    if (!csv) throw UsageError(fmt::format("--csv: cannot write '{}': {}", o.csv_path, std::strerror(errno)));
    csv.precision(17);
    session::write_turnaround_csv_header(csv);
  }
  session::TurnaroundQuery q;
  q.from_s = o.from_s;
  q.to_s = o.to_s;
  if (o.gyro >= 0) q.gyro = static_cast<std::size_t>(o.gyro);
  const session::TurnaroundSpan span = session::read_turnaround_table(
      o.file, q, [&](const TurnaroundRecord& t) {
        if (csv.is_open()) session::write_turnaround_csv_row(csv, t);
      });
  if (csv.is_open() && !csv.flush()) throw std::runtime_error(fmt::format("--csv: writing '{}' failed (disk full?)", o.csv_path));
  fmt::print("file        {}\n", o.file);
  fmt::print("span        {} to {}{}\n", seconds_or_end(o.from_s), seconds_or_end(o.to_s),
             q.gyro ? fmt::format(", gyro {}", *q.gyro) : std::string());
  if (span.by_index) {
    fmt::print("read        {} table chunks ({} rows), found by the file's table index; {} other table chunks not read\n",
               span.chunks_read, span.rows_read, span.chunks_skipped);
  } else {
    fmt::print("read        {} table chunks ({} rows), found by walking the chunk headers; {} other chunks passed "
               "over by their header\n", span.chunks_read, span.rows_read, span.chunks_skipped);
    fmt::print("index       none usable: {}\n", span.walk_reason);
  }
  if (span.made_by.is_object()) {
    std::string by;
    for (const auto& e : span.made_by.value("estimators", nlohmann::json::array())) {
      by += fmt::format("{}{} {} (skip {}, fit {})", by.empty() ? "" : "; ", e.value("gyro", std::string("?")),
                        e.value("kind", std::string("?")), e.value("skip", 0), e.value("fit", 0));
    }
    fmt::print("made by     compensator '{}': {}\n", span.made_by.value("compensator", std::string("?")), by);
  }
  for (const std::string& p : span.problems) fmt::print("problem     {}\n", p);
  if (span.rows_of_unknown_gyros > 0) {
    fmt::print("problem     {} rows name a gyro the file's metadata does not have: not counted\n",
               span.rows_of_unknown_gyros);
  }
  if (!span.has_table) {
    fmt::print("no turnaround table in this file (recorded by an older rlgc, or not by a session): "
               "`rlgc export {} --turnarounds FILE` recomputes one\n", o.file);
  } else if (span.gyros.empty()) {
    fmt::print("no turnarounds in this span\n");
  }
  for (const session::TurnaroundSpanFigures& g : span.gyros) {
    std::string health;
    for (std::size_t i = 1; i < g.health.size(); ++i) {
      if (g.health[i] == 0) continue;
      health += fmt::format("{}{} {}", health.empty() ? "" : ", ", g.health[i], to_string(static_cast<ModelHealth>(i)));
    }
    fmt::print("gyro {}      {} turnarounds from {:.3f} to {:.3f} s, {} estimated, {} with chatter merged\n", g.gyro,
               g.rows, g.first_s, g.last_s, g.estimated, g.chattered);
    fmt::print("            applied step RMS {:.4g} rad; fits' own sigma median {}\n", g.rms_applied_rad,
               g.median_fit_sigma_rad ? fmt::format("{:.3g} rad", *g.median_fit_sigma_rad)
                                      : std::string("n/a (no fit reported one)"));
    if (!health.empty()) fmt::print("            model: {}\n", health);
  }
  if (csv.is_open()) fmt::print("rows        -> {}\n", o.csv_path);
  if (json) json->write(span.to_json());
}

}  // namespace

void register_turnarounds(CLI::App& app) {
  auto o = std::make_shared<TurnaroundsOptions>();
  CLI::App* sub = app.add_subcommand(
      "turnarounds",
      "The turnaround table a session kept in its recording, for any span of card time: per-gyro figures and the rows "
      "as CSV (only the span's chunks are read)");
  sub->add_option("FILE", o->file, "recording (.rlg) written by `rlgc bench` or `rlgc record`")->required();
  sub->add_option("--from", o->from_s, "start of the span, card time (s)")->capture_default_str();
  sub->add_option("--to", o->to_s, "end of the span, card time (s; default: the end)");
  sub->add_option("--gyro", o->gyro, "only this gyro (index from 0; default: every gyro)");
  sub->add_option("--csv", o->csv_path, "write the span's rows as CSV (the columns of `--turnarounds`)");
  sub->add_option("--json", o->json_path, "write the figures as JSON");
  sub->callback([o] { run_turnarounds(*o); });
}

}  // namespace rlgc::cli
