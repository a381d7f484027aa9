// rlgc paper: the seed paper's numerical study, reproduced on the virtual gyro.
// 15, 28 and 34 cm triangles × 20 and 100 MHz cards × every estimator, truth-based and
// Allan-based random walk, Fig. 9 (estimated vs true step), Figs. 10–11 (integrated error),
// and the alignment-time reduction, against the paper's claim (RW 1/2–1/3, time 1/4–1/9).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <mutex>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace rlgc::cli {
namespace {

constexpr std::array kLengths_m{0.15, 0.28, 0.34};
constexpr std::array kClocks_hz{20e6, 100e6};
constexpr std::array kEstimators{EstimatorKind::paper, EstimatorKind::joint, EstimatorKind::model};
/// Fig. 9 shows this many turnarounds of the 28 cm, 100 MHz case.
constexpr std::size_t kFig9Turnarounds = 60;
/// Figs. 10–11 sample the integrated error this often.
constexpr double kFig10Step_s = 0.25;
/// The study's dither (the virtual gyro's default).
constexpr double kDitherFreq_hz = 400.0;

struct PaperOptions {
  double duration_s = 100.0;
  std::uint64_t seed = 1;
  double accuracy_mil = 1.0;
  double latitude_deg = 37.0;
  std::string json_path;
  std::string results_path = "docs/results.md";
};

struct EstimatorOutcome {
  EstimatorKind kind;
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  double lockin_dps = 0.0;
  double beta_rad = 0.0;
};

struct CaseOutcome {
  double length_m = 0.0;
  double clock_hz = 0.0;
  double k = 0.0;
  std::vector<TurnaroundTruth> truth;
  std::vector<EstimatorOutcome> estimators;
  double wall_s = 0.0;
};

CaseOutcome run_case(double length_m, double clock_hz, const PaperOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  sim::VirtualCardConfig cfg;
  cfg.clock_hz = clock_hz;
  cfg.duration_s = o.duration_s;
  cfg.seed = o.seed;
  cfg.gyros[0].perimeter_m = length_m;
  cfg.gyros[0].latitude_deg = o.latitude_deg;
  sim::VirtualCard card(cfg);
  CaseOutcome out;
  out.length_m = length_m;
  out.clock_hz = clock_hz;
  out.k = cfg.gyros[0].k_fringes_per_rad();
  // Every estimator sees the very same event stream.
  std::vector<Compensator> comps;
  for (const EstimatorKind kind : kEstimators) {
    GyroCompensatorConfig g;
    g.estimator.kind = kind;
    g.k_fringes_per_rad = out.k;
    g.dither_freq_hz = cfg.gyros[0].dither_freq_hz;
    comps.emplace_back(card.info().channels, card.info().clock, std::vector{g});
    out.estimators.push_back(EstimatorOutcome{kind, {}, {}, 0.0, 0.0});
  }
  EventBlock block;
  while (card.read(block)) {
    out.truth.insert(out.truth.end(), block.turnarounds.begin(), block.turnarounds.end());
    for (std::size_t e = 0; e < comps.size(); ++e) {
      comps[e].process(block);
      comps[e].take(out.estimators[e].turns, out.estimators[e].angles);
    }
  }
  for (std::size_t e = 0; e < comps.size(); ++e) {
    out.estimators[e].lockin_dps = rad_per_s_to_deg_per_s(comps[e].gyro(0).model().lockin_rad_per_s());
    out.estimators[e].beta_rad = comps[e].gyro(0).model().beta_rad();
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

struct Row {
  double length_m, clock_hz;
  EstimatorKind kind;
  double rw_unc, rw_comp, ratio, arw_unc, arw_comp, corr, slope, align_unc, align_comp, lockin, beta;
};

Row make_row(const CaseOutcome& c, const EstimatorOutcome& e, const PaperOptions& o) {
  const TruthComparison t = compare_with_truth(e.turns, c.truth, c.k, kDitherFreq_hz);
  const double steady = learning_end_s(e.turns);
  const AllanResult unc = allan_of_angles(e.angles, c.k, false, steady);
  const AllanResult comp = allan_of_angles(e.angles, c.k, true, steady);
  const double lat = deg_to_rad(o.latitude_deg);
  const double acc = o.accuracy_mil * kMil_rad;
  Row r{};
  r.length_m = c.length_m;
  r.clock_hz = c.clock_hz;
  r.kind = e.kind;
  r.rw_unc = rad_per_rt_s_to_deg_per_rt_h(t.rw_uncompensated_rad_per_rt_s);
  r.rw_comp = rad_per_rt_s_to_deg_per_rt_h(t.rw_compensated_rad_per_rt_s);
  r.ratio = r.rw_comp > 0.0 ? r.rw_unc / r.rw_comp : 0.0;
  r.arw_unc = rad_per_rt_s_to_deg_per_rt_h(unc.noise.arw);
  r.arw_comp = rad_per_rt_s_to_deg_per_rt_h(comp.noise.arw);
  r.corr = t.step_corr;
  r.slope = t.step_slope;
  r.align_unc = alignment_time_s(t.rw_uncompensated_rad_per_rt_s, acc, lat);
  r.align_comp = alignment_time_s(t.rw_compensated_rad_per_rt_s, acc, lat);
  r.lockin = e.lockin_dps;
  r.beta = e.beta_rad;
  return r;
}

nlohmann::json fig9(const CaseOutcome& c) {
  nlohmann::json j = nlohmann::json::object();
  for (const EstimatorOutcome& e : c.estimators) {
    nlohmann::json rows = nlohmann::json::array();
    const auto found = match_to_truth(e.turns, c.truth, kDitherFreq_hz);
    for (std::size_t i = 0; i < c.truth.size() && rows.size() < kFig9Turnarounds; ++i) {
      const TurnaroundRecord* rec = found[i];
      if (rec == nullptr || rec->learning) continue;
      rows.push_back({{"time_s", c.truth[i].time_s}, {"true_step_rad", c.truth[i].true_step_rad},
                      {"estimated_step_rad", rec->applied_step_rad}});
    }
    j[std::string(to_string(e.kind))] = rows;
  }
  return j;
}

nlohmann::json fig10_11(const CaseOutcome& c) {
  // Integrated error (angle, arcsec) without and with each estimator's correction.
  nlohmann::json j = nlohmann::json::object();
  const double to_arcsec = kArcsecPerRad / (kTwoPi * c.k);
  for (const EstimatorOutcome& e : c.estimators) {
    nlohmann::json t_s = nlohmann::json::array();
    nlohmann::json unc = nlohmann::json::array();
    nlohmann::json comp = nlohmann::json::array();
    double sum_true = 0.0;
    double sum_resid = 0.0;
    double next = 0.0;
    const auto found = match_to_truth(e.turns, c.truth, kDitherFreq_hz);
    for (std::size_t i = 0; i < c.truth.size(); ++i) {
      const TurnaroundTruth& t = c.truth[i];
      sum_true += t.true_step_rad;
      sum_resid += t.true_step_rad - (found[i] != nullptr ? found[i]->applied_step_rad : 0.0);
      if (t.time_s >= next) {
        t_s.push_back(t.time_s);
        unc.push_back(sum_true * to_arcsec);
        comp.push_back(sum_resid * to_arcsec);
        next += kFig10Step_s;
      }
    }
    j[std::string(to_string(e.kind))] = {{"time_s", t_s}, {"uncompensated_arcsec", unc},
                                        {"compensated_arcsec", comp}};
  }
  return j;
}

void write_results_md(const std::string& path, const std::vector<Row>& rows, const PaperOptions& o,
                      double wall_s) {
  std::ofstream md(path);
  if (!md) throw std::runtime_error(fmt::format("--results: cannot write '{}'", path));
  md << "# The paper's study, reproduced\n\n";
  md << fmt::format(
      "Written by `rlgc paper --duration {} --seed {}` ({:.0f} s of wall time on the project "
      "machine, 2 cores). Virtual gyro: triangle, Ω_L = 0.05 deg/s, β = 0, 400 Hz dither at 100 deg/s "
      "with 5 % amplitude noise, earth rate at {}°, quadrature readout, dither pick-off; "
      "{} s simulated per length and clock, every estimator on the same events. Random walk "
      "from the truth (full-cycle increments of the lock-in error, methods.md §5) and from the "
      "Allan deviation of the dither-free angle (what a real gyro offers). Alignment time for "
      "{} mil at {}° from the truth-based random walk (eqs. 1–2). The model estimator learns Ω_L "
      "and β online; its first 200 turnarounds (0.25 s) are left out as learning.\n\n",
      o.duration_s, o.seed, wall_s, o.latitude_deg, o.duration_s, o.accuracy_mil, o.latitude_deg);
  md << "Eq. 2 gives the random-walk-limited part of the alignment time only. Once the "
        "compensated random walk nears the quantum limit (≈ 1e-4 deg/√h, eq. 3, not simulated "
        "here) that part falls below a second; a real alignment is then limited by the gyro "
        "bias (eq. 1), the accelerometers and the alignment filter, so read the compensated "
        "times as the end of the random-walk limit, not as a real INS alignment time.\n\n";
  md << "| L (m) | clock | estimator | RW true unc. (deg/√h) | RW true comp. | RW ratio | ARW Allan unc. | "
        "ARW Allan comp. | step corr | step slope | align unc. (s) | align comp. (s) | T unc./T comp. | "
        "learned Ω_L (deg/s) |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    md << fmt::format("| {:.2f} | {:.0f} MHz | {} | {:.5f} | {:.6f} | {:.2f}× | {:.5f} | {:.6f} | {:.3f} | "
                      "{:.3f} | {:.0f} | {:.3g} | {:.3g} | {} |\n",
                      r.length_m, r.clock_hz / 1e6, to_string(r.kind), r.rw_unc, r.rw_comp, r.ratio,
                      r.arw_unc, r.arw_comp, r.corr, r.slope, r.align_unc, r.align_comp,
                      r.align_comp > 0.0 ? r.align_unc / r.align_comp : 0.0,
                      r.kind != EstimatorKind::paper ? fmt::format("{:.4f}", r.lockin) : "—");
  }
  auto range = [&](EstimatorKind k, double clock_hz = 0.0) {
    double lo = 1e300;
    double hi = 0.0;
    for (const Row& r : rows) {
      if (r.kind != k || (clock_hz > 0.0 && r.clock_hz != clock_hz)) continue;
      lo = std::min(lo, r.ratio);
      hi = std::max(hi, r.ratio);
    }
    return std::pair{lo, hi};
  };
  const auto [p_lo, p_hi] = range(EstimatorKind::paper);
  double slope_lo = 1e300;
  double slope_hi = 0.0;
  for (const Row& r : rows) {
    if (r.kind != EstimatorKind::paper) continue;
    slope_lo = std::min(slope_lo, r.slope);
    slope_hi = std::max(slope_hi, r.slope);
  }
  const auto [j_lo, j_hi] = range(EstimatorKind::joint);
  const auto [m_lo, m_hi] = range(EstimatorKind::model);
  md << "\n## Against the paper's claim\n\n";
  md << "The paper claims its compensation cuts the random walk to 1/2–1/3 (ratio 2–3×), so the "
        "alignment time to 1/4–1/9.\n\n";
  md << fmt::format(
      "- **paper** (eqs. 7–9, independent quadratics through the 4 nearest zero crossings of "
      "sin ψ on each side, evaluated at the turnaround): ratio {:.2f}–{:.2f}×. {} Its estimates "
      "follow the true steps but overshoot them: least-squares slope of estimate on truth "
      "{:.2f}–{:.2f}. Each one-sided quadratic is extrapolated to the vertex through the zone "
      "where the lock-in is still acting, so it reads the step as it is developing, plus the "
      "lock-in ripple and the timing noise, amplified by the extrapolation. (With 3 crossings "
      "per side it is worse again: `rlgc simulate --estimator paper --paper-points 3`.)\n",
      p_lo, p_hi,
      p_hi < 1.0 ? "The paper's own method does **not** reproduce its claim here: it makes the "
                   "random walk *worse*."
                 : (p_lo >= 2.0 ? "It reproduces the claim." : "It falls short of the claim."),
      slope_lo, slope_hi);
  const auto [j20_lo, j20_hi] = range(EstimatorKind::joint, 20e6);
  const auto [j100_lo, j100_hi] = range(EstimatorKind::joint, 100e6);
  md << fmt::format(
      "- **joint** (one fit over both sides: the dither's own shape, an s³ term, the step, and "
      "the aliased lock-in ripple; skip 1, fit 10 per side): ratio {:.2f}–{:.2f}× — "
      "{:.2f}–{:.2f}× with a 100 MHz card, only {:.2f}–{:.2f}× at 20 MHz, where 50 ns ticks "
      "are ≈ 5e-3 rad of phase at the fitted crossings and a single turnaround's fit cannot "
      "average that away.\n",
      j_lo, j_hi, j100_lo, j100_hi, j20_lo, j20_hi);
  md << fmt::format(
      "- **model** (first-order Fresnel prediction from the fitted vertex phase and curvature, "
      "with Ω_L and β learned online by recursive least squares): ratio {:.2f}–{:.2f}×, i.e. "
      "alignment time 1/{:.0f}–1/{:.0f}, at both clocks: the model needs only the vertex "
      "phase and curvature of each turnaround, which even a 20 MHz fit gives well, and learns "
      "Ω_L and β from thousands of turnarounds. The remaining error is the second-order part of the "
      "turnaround error that first-order theory does not model (rlgc simulate's "
      "fresnel_rms_rel: 4–6 %).\n",
      m_lo, m_hi, m_lo * m_lo, m_hi * m_hi);
  md << "\nFig. 9 (estimated vs true step per turnaround) and Figs. 10–11 (integrated error) are in "
        "the JSON of `rlgc paper --json`.\n";
}

void run_paper(PaperOptions& o) {
  if (!(o.duration_s >= 10.0)) throw UsageError("--duration must be >= 10 s (Allan needs τ up to seconds)");
  auto json = open_json("--json", o.json_path);
  if (!o.results_path.empty()) {
    const auto parent = std::filesystem::path(o.results_path).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent)) {
      throw UsageError(fmt::format("--results: directory '{}' does not exist", parent.string()));
    }
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::pair<double, double>> cases;
  for (const double l : kLengths_m) {
    for (const double c : kClocks_hz) cases.emplace_back(l, c);
  }
  // Two workers (this machine has two cores); results land in case order.
  std::vector<CaseOutcome> outcomes(cases.size());
  std::mutex print_mutex;
  std::size_t done = 0;
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < cases.size(); i = next++) {
      outcomes[i] = run_case(cases[i].first, cases[i].second, o);
      const std::lock_guard lock(print_mutex);
      ++done;
      fmt::print(stderr, "[{}/{}] {:.2f} m, {:.0f} MHz: {:.1f} s\n", done, cases.size(),
                 cases[i].first, cases[i].second / 1e6, outcomes[i].wall_s);
    }
  };
  auto second = std::async(std::launch::async, worker);
  worker();
  second.get();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<Row> rows;
  nlohmann::json jrows = nlohmann::json::array();
  fmt::print("{:>6} {:>8} {:>9} {:>12} {:>12} {:>8} {:>12} {:>12} {:>8}\n", "L (m)", "clock", "estimator",
             "RW unc", "RW comp", "ratio", "ARW unc", "ARW comp", "corr");
  for (const CaseOutcome& c : outcomes) {
    for (const EstimatorOutcome& e : c.estimators) {
      const Row r = make_row(c, e, o);
      rows.push_back(r);
      fmt::print("{:6.2f} {:6.0f}MHz {:>9} {:12.6f} {:12.6f} {:7.2f}× {:12.6f} {:12.6f} {:8.3f}\n", r.length_m,
                 r.clock_hz / 1e6, to_string(r.kind), r.rw_unc, r.rw_comp, r.ratio, r.arw_unc, r.arw_comp,
                 r.corr);
      jrows.push_back({{"length_m", r.length_m},
                       {"clock_hz", r.clock_hz},
                       {"estimator", std::string(to_string(r.kind))},
                       {"rw_true_uncompensated_deg_rth", r.rw_unc},
                       {"rw_true_compensated_deg_rth", r.rw_comp},
                       {"rw_ratio", r.ratio},
                       {"arw_allan_uncompensated_deg_rth", r.arw_unc},
                       {"arw_allan_compensated_deg_rth", r.arw_comp},
                       {"step_corr", r.corr},
                       {"step_slope", r.slope},
                       {"alignment_time_uncompensated_s", r.align_unc},
                       {"alignment_time_compensated_s", r.align_comp},
                       {"lockin_estimated_dps", r.kind != EstimatorKind::paper ? nlohmann::json(r.lockin) : nlohmann::json()},
                       {"beta_estimated_rad", r.kind != EstimatorKind::paper ? nlohmann::json(r.beta) : nlohmann::json()}});
    }
  }
  fmt::print("{:.1f} s wall\n", wall_s);
  if (!o.results_path.empty()) {
    write_results_md(o.results_path, rows, o, wall_s);
    fmt::print("results written to {}\n", o.results_path);
  }
  if (json) {
    const auto ref = std::find_if(outcomes.begin(), outcomes.end(), [](const CaseOutcome& c) {
      return c.length_m == 0.28 && c.clock_hz == 100e6;
    });
    json->write({{"duration_s", o.duration_s},
                 {"seed", o.seed},
                 {"wall_time_s", wall_s},
                 {"rows", jrows},
                 {"fig9_28cm_100MHz", fig9(*ref)},
                 {"fig10_11_28cm_100MHz", fig10_11(*ref)}});
  }
}

}  // namespace

void register_paper(CLI::App& app) {
  auto o = std::make_shared<PaperOptions>();
  CLI::App* sub = app.add_subcommand(
      "paper", "Reproduce the seed paper's study: 15/28/34 cm × 20/100 MHz × every estimator");
  sub->add_option("--duration", o->duration_s, "simulated time per length and clock (s)")->capture_default_str();
  sub->add_option("--seed", o->seed, "random seed")->capture_default_str();
  sub->add_option("--accuracy", o->accuracy_mil, "alignment accuracy (mil)")->capture_default_str();
  sub->add_option("--latitude", o->latitude_deg, "latitude (deg)")->capture_default_str();
  sub->add_option("--json", o->json_path, "write rows, Fig. 9 and Figs. 10-11 data as JSON");
  sub->add_option("--results", o->results_path, "markdown report to write ('' for none)")
      ->capture_default_str();
  sub->callback([o] { run_paper(*o); });
}

}  // namespace rlgc::cli
