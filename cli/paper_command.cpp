// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc paper: the seed paper's numerical study, reproduced on the virtual gyro (the study
// itself is session::run_paper_study; this renders it).
#include <filesystem>
#include <fstream>
#include <memory>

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
};

void run_paper(const PaperOptions& o) {
  if (!(o.study.duration_s >= 10.0)) throw UsageError("--duration must be >= 10 s (Allan needs τ up to seconds)");
  auto json = open_json("--json", o.json_path);
  if (!o.results_path.empty()) {
    const auto parent = std::filesystem::path(o.results_path).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent)) {
      throw UsageError(fmt::format("--results: directory '{}' does not exist", parent.string()));
    }
  }
  const session::PaperStudy study =
      session::run_paper_study(o.study, [](std::size_t done, std::size_t total, double length_m, double clock_hz, double wall_s) {
        fmt::print(stderr, "[{}/{}] {:.2f} m, {:.0f} MHz: {:.1f} s\n", done, total, length_m, clock_hz / 1e6, wall_s);
      });
  fmt::print("{:>6} {:>8} {:>9} {:>12} {:>12} {:>8} {:>12} {:>12} {:>8}\n", "L (m)", "clock", "estimator", "RW unc",
             "RW comp", "ratio", "ARW unc", "ARW comp", "corr");
  for (const session::PaperRow& r : study.rows) {
    fmt::print("{:6.2f} {:6.0f}MHz {:>9} {:12.6f} {:12.6f} {:7.2f}× {:12.6f} {:12.6f} {:8.3f}\n", r.length_m,
               r.clock_hz / 1e6, to_string(r.kind), r.rw_unc_deg_rth, r.rw_comp_deg_rth, r.ratio, r.arw_unc_deg_rth,
               r.arw_comp_deg_rth, r.step_corr);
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
  sub->add_option("--json", o->json_path, "write rows, Fig. 9 and Figs. 10-11 data as JSON");
  sub->add_option("--results", o->results_path, "markdown report to write ('' for none)")->capture_default_str();
  sub->callback([o] { run_paper(*o); });
}

}  // namespace rlgc::cli
