// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc paper: the seed paper's numerical study, reproduced on the virtual gyro (the study
// itself is session::run_paper_study; this renders it).
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/session/paper_study.hpp"

namespace rlgc::cli {
namespace {

struct PaperOptions {
  session::PaperStudyOptions study;
  std::string json_path;
  std::string results_path = "docs/results.md";
  std::string cases = "all";
};

void run_paper(PaperOptions o) {
  if (o.cases != "paper" && o.cases != "real" && o.cases != "all") {
    throw UsageError(fmt::format("--cases must be paper, real or all (got '{}')", o.cases));
  }
  o.study.paper_cases = o.cases != "real";
  o.study.real_gyro_cases = o.cases != "paper";
  if (!(o.study.duration_s >= 10.0)) throw UsageError("--duration must be >= 10 s (Allan needs τ up to seconds)");
  auto json = open_json("--json", o.json_path);
  if (!o.results_path.empty()) {
    const auto parent = std::filesystem::path(o.results_path).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent)) {
      throw UsageError(fmt::format("--results: directory '{}' does not exist", parent.string()));
    }
  }
  const session::PaperStudy study =
      session::run_paper_study(o.study, [](std::size_t done, std::size_t total, const std::string& label, double wall_s) {
        fmt::print(stderr, "[{}/{}] {}: {:.1f} s\n", done, total, label, wall_s);
      });
  fmt::print("{:>17} {:>6} {:>9} {:>9} {:>12} {:>12} {:>8} {:>12} {:>12} {:>8}\n", "case", "L (m)", "clock",
             "estimator", "RW unc", "RW comp", "ratio", "ARW unc", "ARW comp", "corr");
  for (const session::PaperRow& r : study.rows) {
    // An Allan curve without a τ^-½ term gives no ARW: "n/a", not 0.
    const auto arw = [](const std::optional<double>& v) { return v ? fmt::format("{:12.6f}", *v) : fmt::format("{:>12}", "n/a"); };
    fmt::print("{:>17} {:6.2f} {:>9} {:>9} {:12.6f} {:12.6f} {:7.2f}× {} {} {:8.3f}\n", r.gyro_case, r.length_m,
               session::clock_label(r.clock_hz), to_string(r.kind), r.rw_unc_deg_rth, r.rw_comp_deg_rth, r.ratio,
               arw(r.arw_unc_deg_rth), arw(r.arw_comp_deg_rth), r.step_corr);
  }
  fmt::print("{:.1f} s wall\n", study.wall_s);
  if (!o.results_path.empty()) {
    std::ofstream md(o.results_path);
    md << study.to_markdown();
    if (!md) throw std::runtime_error(fmt::format("--results: cannot write '{}'", o.results_path));
    fmt::print("results written to {}\n", o.results_path);
  }
  if (json) json->write(study.to_json());
}

}  // namespace

void register_paper(CLI::App& app) {
  auto o = std::make_shared<PaperOptions>();
  CLI::App* sub = app.add_subcommand(
      "paper", "Reproduce the seed paper's study: 15/28/34 cm × 20/100 MHz × every estimator");
  sub->add_option("--duration", o->study.duration_s, "simulated time per length and clock (s)")->capture_default_str();
  sub->add_option("--seed", o->study.seed, "random seed")->capture_default_str();
  sub->add_option("--accuracy", o->study.accuracy_mil, "alignment accuracy (mil)")->capture_default_str();
  sub->add_option("--latitude", o->study.latitude_deg, "latitude (deg)")->capture_default_str();
  sub->add_option("--jobs", o->study.jobs, "cases run side by side")->capture_default_str();
  sub->add_option("--cases", o->cases,
                  "paper: the paper's gyro over 15/28/34 cm x 20/100 MHz | real: a 28 cm gyro with lock-in harmonics, "
                  "warm-up, drift walks, an off-nominal or distorted dither, at 100 and 20 MHz and on a time tagger | all")
      ->capture_default_str();
  sub->add_option("--json", o->json_path, "write rows, Fig. 9 and Figs. 10-11 data as JSON");
  sub->add_option("--results", o->results_path, "markdown report to write ('' for none)")->capture_default_str();
  sub->callback([o] { run_paper(*o); });
}

}  // namespace rlgc::cli
