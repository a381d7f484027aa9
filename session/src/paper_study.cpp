// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/paper_study.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <mutex>

#include <fmt/format.h>

#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/session/result_collector.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

/// A curve that gives no ARW: no τ^-½ term, or the noise terms do not describe it (docs/allan.md).
constexpr const char* kNoArw = "**not measured**: a curve gave no ARW (no τ^-½ term, or not white angle noise and a walk)";

nlohmann::json or_null(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

/// a/b where a was measured and b > 0.
std::optional<double> over(const std::optional<double>& a, double b) {
  return a && b > 0.0 ? std::optional<double>(*a / b) : std::nullopt;
}
std::optional<double> over(const std::optional<double>& a, const std::optional<double>& b) {
  return b ? over(a, *b) : std::nullopt;
}

/// A measured figure in fixed notation, "n/a" where it was not measured.
std::string fixed(const std::optional<double>& v, int digits) {
  return v ? fmt::format("{:.{}f}", *v, digits) : std::string("n/a");
}

/// In three significant digits: a compensated walk of 5e-6 deg/√h to six decimals kept one.
std::string significant(const std::optional<double>& v) { return v ? fmt::format("{:.3g}", *v) : std::string("n/a"); }

/// Within `tolerance` of 1: false also where it was not measured.
bool near_one(const std::optional<double>& v, double tolerance) { return v && std::abs(*v - 1.0) <= tolerance; }

constexpr std::array kLengths_m{0.15, 0.28, 0.34};
constexpr std::array kClocks_hz{20e6, 100e6};
constexpr std::array kEstimators{EstimatorKind::paper, EstimatorKind::joint, EstimatorKind::model};
/// The case Figs. 9–11 show.
constexpr double kFigureLength_m = 0.28;
constexpr double kFigureClock_hz = 100e6;
/// Fig. 9 shows this many turnarounds.
constexpr std::size_t kFig9Turnarounds = 60;
/// Figs. 10–11 sample the integrated error this often.
constexpr double kFig10Step_s = 0.25;
/// The model's learning phase the study leaves out (EstimatorSettings::model_warmup at 800 Hz).
constexpr const char* kLearningNote = "its first 200 turnarounds (0.25 s)";

/// One simulated case: a gyro and a card, the paper's or one beyond it.
struct StudyCase {
  std::string name = "nominal";
  double length_m = kFigureLength_m;
  double clock_hz = kFigureClock_hz;
  std::function<void(sim::VirtualCardConfig&)> tweak;  ///< what makes it a real gyro
  [[nodiscard]] std::string label() const {
    return fmt::format("{} {:.2f} m, {}", name, length_m, clock_label(clock_hz));
  }
};

/// Time-tagger timing: picosecond ticks with Gaussian jitter.
constexpr double kTaggerClock_hz = 1e12;
constexpr double kTaggerJitter_s = 20e-12;

/// The real-gyro cases (issue 12, item 1, at the strengths it names): each physics the
/// paper's model lacks, alone, on the 28 cm gyro.
std::vector<StudyCase> real_gyro_cases() {
  using Tweak = std::function<void(sim::VirtualCardConfig&)>;
  const std::vector<std::pair<std::string, Tweak>> physics{
      {"harmonics",
       [](sim::VirtualCardConfig& c) { c.gyros[0].lockin_harmonics = {{2, 0.3, 0.7}, {3, 0.15, 1.9}}; }},
      {"warm-up",
       [](sim::VirtualCardConfig& c) {
         c.gyros[0].beta_warmup_rad = 5.0;
         c.gyros[0].lockin_warmup = 0.3;
         c.gyros[0].warmup_time_s = 5.0;
       }},
      {"drift walk",
       [](sim::VirtualCardConfig& c) {
         c.gyros[0].beta_walk_rad_per_rt_s = 0.3;
         c.gyros[0].lockin_walk_per_rt_s = 0.05;
       }},
      {"detuned dither", [](sim::VirtualCardConfig& c) { c.gyros[0].dither_detune_hz = 15.0; }},
      {"distorted dither", [](sim::VirtualCardConfig& c) { c.gyros[0].dither_distortion = 0.05; }},
      {"warming dither",
       [](sim::VirtualCardConfig& c) {
         c.gyros[0].dither_warmup_hz = 0.4;
         c.gyros[0].warmup_time_s = 20.0;
       }},
  };
  std::vector<StudyCase> cases;
  for (const double clock : {100e6, 20e6}) {
    for (const auto& [name, tweak] : physics) cases.push_back(StudyCase{name, kFigureLength_m, clock, tweak});
  }
  cases.push_back(StudyCase{"time tagger", kFigureLength_m, kTaggerClock_hz,
                            [](sim::VirtualCardConfig& c) { c.jitter_s = kTaggerJitter_s; }});
  return cases;
}

struct CaseOutcome {
  std::string gyro_case;
  double length_m = 0.0;
  double clock_hz = 0.0;
  std::vector<PaperRow> rows;
  nlohmann::json fig9;
  nlohmann::json fig10_11;
  double wall_s = 0.0;
};

nlohmann::json fig9(const ResultCollector& r, double dither_freq_hz) {
  nlohmann::json j = nlohmann::json::object();
  const std::vector<TurnaroundTruth>& truth = r.truth()[0];
  for (std::size_t e = 0; e < kEstimators.size(); ++e) {
    nlohmann::json rows = nlohmann::json::array();
    const auto found = match_to_truth(r.results()[e][0].turns, truth, dither_freq_hz);
    for (std::size_t i = 0; i < truth.size() && rows.size() < kFig9Turnarounds; ++i) {
      const TurnaroundRecord* rec = found[i];
      if (rec == nullptr || rec->learning) continue;
      rows.push_back({{"time_s", truth[i].time_s}, {"true_step_rad", truth[i].true_step_rad},
                      {"estimated_step_rad", rec->applied_step_rad}});
    }
    j[std::string(to_string(kEstimators[e]))] = rows;
  }
  return j;
}

nlohmann::json fig10_11(const ResultCollector& r, double k, double dither_freq_hz) {
  // Integrated error (angle, arcsec) without and with each estimator's correction.
  nlohmann::json j = nlohmann::json::object();
  const double to_arcsec = kArcsecPerRad / (kTwoPi * k);
  const std::vector<TurnaroundTruth>& truth = r.truth()[0];
  for (std::size_t e = 0; e < kEstimators.size(); ++e) {
    nlohmann::json t_s = nlohmann::json::array();
    nlohmann::json unc = nlohmann::json::array();
    nlohmann::json comp = nlohmann::json::array();
    double sum_true = 0.0;
    double sum_resid = 0.0;
    double next = 0.0;
    const auto found = match_to_truth(r.results()[e][0].turns, truth, dither_freq_hz);
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const TurnaroundTruth& t = truth[i];
      sum_true += t.true_step_rad;
      sum_resid += t.true_step_rad - (found[i] != nullptr ? found[i]->applied_step_rad : 0.0);
      if (t.time_s >= next) {
        t_s.push_back(t.time_s);
        unc.push_back(sum_true * to_arcsec);
        comp.push_back(sum_resid * to_arcsec);
        next += kFig10Step_s;
      }
    }
    j[std::string(to_string(kEstimators[e]))] = {{"time_s", t_s}, {"uncompensated_arcsec", unc},
                                                {"compensated_arcsec", comp}};
  }
  return j;
}

CaseOutcome run_case(const StudyCase& sc, const PaperStudyOptions& o) {
  const double length_m = sc.length_m;
  const double clock_hz = sc.clock_hz;
  const auto start = std::chrono::steady_clock::now();
  SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = Pacing::max;
  c.source.simulator.clock_hz = clock_hz;
  c.source.simulator.seed = o.seed;
  c.source.simulator.gyros[0].perimeter_m = length_m;
  c.source.simulator.gyros[0].latitude_deg = o.latitude_deg;
  if (sc.tweak) sc.tweak(c.source.simulator);
  c.duration_s = o.duration_s;
  c.accuracy_mil = o.accuracy_mil;
  c.arw_refresh_s = 0.0;
  c.compensators.clear();
  for (const EstimatorKind kind : kEstimators) {
    CompensatorSpec spec;
    spec.name = std::string(to_string(kind));
    spec.estimator.kind = kind;
    spec.angle_source = AngleSource::pickoff;
    c.compensators.push_back(spec);
  }
  // The 28 cm gyro's cases also run the model with the angle from the edges alone, on the
  // very same events: how the angle without a pick-off compares with the pick-off's.
  if (length_m == kFigureLength_m) {
    CompensatorSpec spec;
    spec.name = "model, angle from the edges";
    spec.estimator.kind = EstimatorKind::model;
    spec.angle_source = AngleSource::edges;
    c.compensators.push_back(spec);
  }
  Session session(c);
  auto collector = std::make_shared<ResultCollector>();
  session.subscribe(collector);
  const SessionSummary summary = session.run();
  const GyroSummary& g = summary.gyros.at(0);
  const double k = session.start().gyros[0].profile.effective_k_fringes_per_rad();
  const double dither_hz = session.start().gyros[0].profile.effective_dither_freq_hz();
  const double lat = deg_to_rad(o.latitude_deg);
  const double acc = o.accuracy_mil * kMil_rad;
  CaseOutcome out;
  out.gyro_case = sc.name;
  out.length_m = length_m;
  out.clock_hz = clock_hz;
  for (const CompensationFigures& f : g.compensations) {
    const TruthComparison& t = f.truth.value();
    PaperRow r;
    r.gyro_case = sc.name;
    r.length_m = length_m;
    r.clock_hz = clock_hz;
    r.kind = f.estimator;
    r.angle_source = f.angle_source;
    r.rw_unc_deg_rth = rad_per_rt_s_to_deg_per_rt_h(t.rw_uncompensated_rad_per_rt_s);
    r.rw_comp_deg_rth = rad_per_rt_s_to_deg_per_rt_h(t.rw_compensated_rad_per_rt_s);
    r.ratio = r.rw_comp_deg_rth > 0.0 ? r.rw_unc_deg_rth / r.rw_comp_deg_rth : 0.0;
    const auto arw = [](const AllanResult& a) {
      return a.noise.arw > 0.0 ? std::optional<double>(rad_per_rt_s_to_deg_per_rt_h(a.noise.arw)) : std::nullopt;
    };
    r.arw_unc_deg_rth = arw(f.allan_uncompensated);
    r.arw_comp_deg_rth = arw(f.allan_compensated);
    r.step_corr = t.step_corr;
    r.step_slope = t.step_slope;
    if (g.simulator) r.fresnel_rms_rel = g.simulator->truth.fresnel_rms_rel;
    r.align_unc_s = alignment_time_s(t.rw_uncompensated_rad_per_rt_s, acc, lat);
    r.align_comp_s = alignment_time_s(t.rw_compensated_rad_per_rt_s, acc, lat);
    if (f.estimator != EstimatorKind::paper && f.lockin_rad_per_s) {
      r.lockin_deg_per_s = rad_per_s_to_deg_per_s(*f.lockin_rad_per_s);
      r.beta_rad = f.beta_rad;
    }
    if (f.model_health) {
      const auto& h = *f.model_health;
      const std::uint64_t applied = h.consistent + h.blended + h.fallback;
      if (applied > 0) r.model_disagreed = static_cast<double>(h.blended + h.fallback) / static_cast<double>(applied);
    }
    out.rows.push_back(r);
  }
  if (sc.name == "nominal" && length_m == kFigureLength_m && clock_hz == kFigureClock_hz) {
    out.fig9 = fig9(*collector, dither_hz);
    out.fig10_11 = fig10_11(*collector, k, dither_hz);
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

std::string clock_label(double clock_hz) {
  if (clock_hz >= kTaggerClock_hz) return fmt::format("{:g} ps", 1e12 / clock_hz);
  return fmt::format("{:g} MHz", clock_hz / 1e6);
}

PaperStudy run_paper_study(const PaperStudyOptions& o, const PaperProgress& progress) {
  if (!(o.duration_s >= 10.0)) {
    throw SessionError(ErrorKind::config, "duration must be >= 10 s (Allan needs τ up to seconds)", "duration");
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<StudyCase> cases;
  if (o.paper_cases) {
    for (const double l : kLengths_m) {
      for (const double c : kClocks_hz) cases.push_back(StudyCase{"nominal", l, c, {}});
    }
  }
  if (o.real_gyro_cases) {
    for (StudyCase& c : real_gyro_cases()) cases.push_back(std::move(c));
  }
  if (cases.empty()) throw SessionError(ErrorKind::config, "no cases to run (paper and real-gyro cases both off)", "cases");
  // Results land in case order whatever the number of workers.
  std::vector<CaseOutcome> outcomes(cases.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < cases.size(); i = next++) {
      outcomes[i] = run_case(cases[i], o);
      const std::lock_guard lock(progress_mutex);
      ++done;
      if (progress) progress(done, cases.size(), cases[i].label(), outcomes[i].wall_s);
    }
  };
  std::vector<std::future<void>> helpers;
  for (unsigned j = 1; j < std::max(1U, o.jobs); ++j) helpers.push_back(std::async(std::launch::async, worker));
  worker();
  for (auto& h : helpers) h.get();

  PaperStudy study;
  study.options = o;
  study.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const CaseOutcome& c : outcomes) {
    study.rows.insert(study.rows.end(), c.rows.begin(), c.rows.end());
    if (!c.fig9.is_null()) {
      study.fig9_28cm_100mhz = c.fig9;
      study.fig10_11_28cm_100mhz = c.fig10_11;
    }
  }
  return study;
}

nlohmann::json PaperStudy::to_json() const {
  nlohmann::json rows_json = nlohmann::json::array();
  for (const PaperRow& r : rows) {
    rows_json.push_back({{"case", r.gyro_case},
                         {"model_disagreed", or_null(r.model_disagreed)},
                         {"length_m", r.length_m},
                         {"clock_hz", r.clock_hz},
                         {"estimator", std::string(to_string(r.kind))},
                         {"angle_source", std::string(to_string(r.angle_source))},
                         {"rw_true_uncompensated_deg_rth", r.rw_unc_deg_rth},
                         {"rw_true_compensated_deg_rth", r.rw_comp_deg_rth},
                         {"rw_ratio", r.ratio},
                         {"arw_allan_uncompensated_deg_rth", or_null(r.arw_unc_deg_rth)},
                         {"arw_allan_compensated_deg_rth", or_null(r.arw_comp_deg_rth)},
                         {"step_corr", r.step_corr},
                         {"step_slope", r.step_slope},
                         {"fresnel_rms_rel", or_null(r.fresnel_rms_rel)},
                         {"alignment_time_uncompensated_s", r.align_unc_s},
                         {"alignment_time_compensated_s", r.align_comp_s},
                         {"lockin_estimated_dps", or_null(r.lockin_deg_per_s)},
                         {"beta_estimated_rad", or_null(r.beta_rad)}});
  }
  return {{"duration_s", options.duration_s},
          {"seed", options.seed},
          {"wall_time_s", wall_s},
          {"rows", rows_json},
          {"fig9_28cm_100MHz", fig9_28cm_100mhz},
          {"fig10_11_28cm_100MHz", fig10_11_28cm_100mhz}};
}

namespace {

/// The cases beyond the paper's gyro against issue 12's targets.
std::string real_gyro_markdown(const std::vector<PaperRow>& rows, const PaperStudyOptions& o) {
  std::string md;
  md += "\n## Beyond the paper's gyro\n\n";
  md += fmt::format(
      "The same 28 cm gyro with, one at a time, what a real gyro adds to the paper's model "
      "(docs/virtual-gyro.md): lock-in harmonics h₂ = 0.3, h₃ = 0.15; a warm-up (β + 5 rad, Ω_L + 30 % "
      "with τ = 5 s: 1 rad/s at first); random walks of β (0.3 rad/√s) and Ω_L (5 %/√s); a dither "
      "15 Hz off the 400 Hz the compensator is told; a 5 % third harmonic in the dither; a dither "
      "whose resonance moves 0.4 Hz as the gyro warms (τ = 20 s), which the compensator is not told; and "
      "picosecond time-tagger timestamps with 20 ps jitter. {} s per case, seed {}, default settings "
      "(the model: 3 harmonics, a bank of memories, the consistency check). `disagreed`: share of "
      "the settled turnarounds where the model's check blended it with the fits or fell back. "
      "Allan/truth: the Allan ARW over the truth's random walk (1.00 = agreement).\n\n",
      o.duration_s, o.seed);
  md += "| case | clock | estimator | RW true unc. | RW true comp. | ratio | Allan/truth unc. | Allan/truth comp. | "
        "disagreed |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const PaperRow& r : rows) {
    md += fmt::format("| {} | {} | {} | {:.5f} | {:.3g} | {:.2f}× | {} | {} | {} |\n", r.gyro_case,
                      clock_label(r.clock_hz), to_string(r.kind), r.rw_unc_deg_rth, r.rw_comp_deg_rth, r.ratio,
                      fixed(over(r.arw_unc_deg_rth, r.rw_unc_deg_rth), 2),
                      fixed(over(r.arw_comp_deg_rth, r.rw_comp_deg_rth), 2),
                      r.model_disagreed ? fmt::format("{:.0f} %", 100.0 * *r.model_disagreed) : "—");
  }
  // Targets: ≥ 10× at 100 MHz and on the tagger, ≥ 5× at 20 MHz; never worse than joint by
  // more than 10 %; Allan within 10 % of the truth.
  md += "\nAgainst the targets (model with default settings):\n\n";
  for (const PaperRow& m : rows) {
    if (m.kind != EstimatorKind::model) continue;
    const PaperRow* joint = nullptr;
    for (const PaperRow& j : rows) {
      if (j.kind == EstimatorKind::joint && j.gyro_case == m.gyro_case && j.clock_hz == m.clock_hz) joint = &j;
    }
    constexpr double kTargetFine = 10.0;
    constexpr double kTargetCoarse = 5.0;
    constexpr double kCoarseClock_hz = 50e6;
    const double target = m.clock_hz < kCoarseClock_hz ? kTargetCoarse : kTargetFine;
    const std::optional<double> unc_ratio = over(m.arw_unc_deg_rth, m.rw_unc_deg_rth);
    const std::optional<double> comp_ratio = over(m.arw_comp_deg_rth, m.rw_comp_deg_rth);
    constexpr double kAllanTolerance = 0.10;
    constexpr double kJointTolerance = 0.9;
    md += fmt::format("- {}, {}: {:.1f}× (target ≥ {:.0f}×: {}); {:.2f}× the joint's ({}); Allan/truth {} and "
                      "{} ({})\n",
                      m.gyro_case, clock_label(m.clock_hz), m.ratio, target, m.ratio >= target ? "met" : "**not met**",
                      joint != nullptr && joint->ratio > 0.0 ? m.ratio / joint->ratio : 0.0,
                      joint != nullptr && m.ratio >= kJointTolerance * joint->ratio ? "not worse" : "**worse**",
                      fixed(unc_ratio, 2), fixed(comp_ratio, 2),
                      !unc_ratio || !comp_ratio        ? kNoArw
                      : near_one(unc_ratio, kAllanTolerance) && near_one(comp_ratio, kAllanTolerance) ? "within 10 %"
                                                                                                       : "**beyond 10 %**");
  }
  return md;
}

/// The angle from the edges against the pick-off's, on the same events (issue 12, item 4).
std::string edge_angle_markdown(const std::vector<PaperRow>& edges, const std::vector<PaperRow>& all) {
  std::string md;
  md += "\n## The angle without a pick-off\n\n";
  md += "The model once more on each 28 cm case's events, its dither-free angle now fitted to the beat's "
        "crossings alone (`--angle-from edges`, docs/compensator.md \"The angle without a pick-off\"): "
        "its Allan ARW over the pick-off angle's (target: within 15 %), and both over the truth's random "
        "walk.\n\n";
  md += "| case | clock | edges/pick-off unc. | edges/pick-off comp. | Allan/truth unc. (edges, pick-off) | "
        "Allan/truth comp. (edges, pick-off) | verdict |\n|---|---|---|---|---|---|---|\n";
  constexpr double kTolerance = 0.15;
  for (const PaperRow& e : edges) {
    const PaperRow* p = nullptr;
    for (const PaperRow& r : all) {
      if (r.angle_source == AngleSource::pickoff && r.kind == e.kind && r.gyro_case == e.gyro_case &&
          r.clock_hz == e.clock_hz && r.length_m == e.length_m) {
        p = &r;
      }
    }
    if (p == nullptr) continue;
    const std::optional<double> unc = over(e.arw_unc_deg_rth, p->arw_unc_deg_rth);
    const std::optional<double> comp = over(e.arw_comp_deg_rth, p->arw_comp_deg_rth);
    const std::optional<double> edge_truth = over(e.arw_comp_deg_rth, e.rw_comp_deg_rth);
    const std::optional<double> pickoff_truth = over(p->arw_comp_deg_rth, p->rw_comp_deg_rth);
    std::string verdict = "within 15 %";
    if (!unc || !comp || !edge_truth || !pickoff_truth) {
      verdict = kNoArw;
    } else if (!near_one(unc, kTolerance) || !near_one(comp, kTolerance)) {
      // Which of the two is off: the truth tells.
      verdict = std::abs(*pickoff_truth - 1.0) > std::abs(*edge_truth - 1.0)
                    ? fmt::format("**beyond 15 %**: the pick-off angle is {:.0f} % off the truth, the edges' {:.0f} %",
                                  100.0 * std::abs(*pickoff_truth - 1.0), 100.0 * std::abs(*edge_truth - 1.0))
                    : "**beyond 15 %**";
    }
    md += fmt::format("| {} | {} | {} | {} | {}, {} | {}, {} | {} |\n", e.gyro_case, clock_label(e.clock_hz),
                      fixed(unc, 3), fixed(comp, 3), fixed(over(e.arw_unc_deg_rth, e.rw_unc_deg_rth), 2),
                      fixed(over(p->arw_unc_deg_rth, p->rw_unc_deg_rth), 2), fixed(edge_truth, 2),
                      fixed(pickoff_truth, 2), verdict);
  }
  return md;
}

}  // namespace

std::string PaperStudy::to_markdown() const {
  const PaperStudyOptions& o = options;
  std::vector<PaperRow> nominal;
  std::vector<PaperRow> real;
  std::vector<PaperRow> edges;
  for (const PaperRow& r : rows) {
    if (r.angle_source == AngleSource::edges) {
      edges.push_back(r);
    } else {
      (r.gyro_case == "nominal" ? nominal : real).push_back(r);
    }
  }
  std::string md;
  md += "# The paper's study, reproduced\n\n";
  if (nominal.empty()) {
    if (!real.empty()) md += real_gyro_markdown(real, o);
    if (!edges.empty()) md += edge_angle_markdown(edges, rows);
    return md;
  }
  md += fmt::format(
      "Written by `rlgc paper --duration {} --seed {}` ({:.0f} s of wall time on the project "
      "machine, {} case{} at a time). Virtual gyro: triangle, Ω_L = 0.05 deg/s, β = 0, 400 Hz dither at 100 deg/s "
      "with 5 % amplitude noise, earth rate at {}°, quadrature readout, dither pick-off; "
      "{} s simulated per length and clock, every estimator on the same events. Random walk "
      "from the truth (full-cycle increments of the lock-in error, methods.md §5) and from the "
      "Allan deviation of the dither-free angle (what a real gyro offers). Alignment time for "
      "{} mil at {}° from the truth-based random walk (eqs. 1–2). The model estimator learns Ω_L "
      "and β online; {} are left out as learning.\n\n",
      o.duration_s, o.seed, wall_s, std::max(1U, o.jobs), o.jobs > 1 ? "s" : "", o.latitude_deg, o.duration_s,
      o.accuracy_mil, o.latitude_deg, kLearningNote);
  md += "Eq. 2 gives the random-walk-limited part of the alignment time only. Once the "
        "compensated random walk nears the quantum limit (≈ 1e-4 deg/√h, eq. 3, not simulated "
        "here) that part falls below a second; a real alignment is then limited by the gyro "
        "bias (eq. 1), the accelerometers and the alignment filter, so read the compensated "
        "times as the end of the random-walk limit, not as a real INS alignment time.\n\n";
  md += "| L (m) | clock | estimator | RW true unc. (deg/√h) | RW true comp. | RW ratio | ARW Allan unc. | "
        "ARW Allan comp. | step corr | step slope | align unc. (s) | align comp. (s) | T unc./T comp. | "
        "learned Ω_L (deg/s) |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PaperRow& r : nominal) {
    md += fmt::format("| {:.2f} | {:.0f} MHz | {} | {:.5f} | {:.3g} | {:.2f}× | {} | {} | {:.3f} | "
                      "{:.3f} | {:.0f} | {:.3g} | {:.3g} | {} |\n",
                      r.length_m, r.clock_hz / 1e6, to_string(r.kind), r.rw_unc_deg_rth, r.rw_comp_deg_rth, r.ratio,
                      fixed(r.arw_unc_deg_rth, 5), significant(r.arw_comp_deg_rth), r.step_corr, r.step_slope, r.align_unc_s, r.align_comp_s,
                      r.align_comp_s > 0.0 ? r.align_unc_s / r.align_comp_s : 0.0,
                      r.lockin_deg_per_s ? fmt::format("{:.4f}", *r.lockin_deg_per_s) : "—");
  }
  auto range = [&](EstimatorKind k, double clock_hz = 0.0) {
    double lo = 1e300;
    double hi = 0.0;
    for (const PaperRow& r : nominal) {
      if (r.kind != k || (clock_hz > 0.0 && r.clock_hz != clock_hz)) continue;
      lo = std::min(lo, r.ratio);
      hi = std::max(hi, r.ratio);
    }
    return std::pair{lo, hi};
  };
  const auto [p_lo, p_hi] = range(EstimatorKind::paper);
  double slope_lo = 1e300;
  double slope_hi = 0.0;
  for (const PaperRow& r : nominal) {
    if (r.kind != EstimatorKind::paper) continue;
    slope_lo = std::min(slope_lo, r.step_slope);
    slope_hi = std::max(slope_hi, r.step_slope);
  }
  const auto [j_lo, j_hi] = range(EstimatorKind::joint);
  const auto [m_lo, m_hi] = range(EstimatorKind::model);
  double fresnel_lo = 1e300;
  double fresnel_hi = 0.0;
  for (const PaperRow& r : nominal) {
    if (!r.fresnel_rms_rel) continue;
    fresnel_lo = std::min(fresnel_lo, *r.fresnel_rms_rel);
    fresnel_hi = std::max(fresnel_hi, *r.fresnel_rms_rel);
  }
  const std::string fresnel_range = fresnel_hi > 0.0 ? fmt::format("{:.2f}–{:.2f} %", 100.0 * fresnel_lo, 100.0 * fresnel_hi)
                                                     : std::string("n/a (no truth summary)");
  md += "\n## Against the paper's claim\n\n";
  md += "The paper claims its compensation cuts the random walk to 1/2–1/3 (ratio 2–3×), so the "
        "alignment time to 1/4–1/9.\n\n";
  md += fmt::format(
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
  md += fmt::format(
      "- **joint** (one fit over both sides: the dither's own shape and its amplitude's change, the step, and "
      "the aliased lock-in ripple; skip {}, fit {} per side): ratio {:.2f}–{:.2f}× — "
      "{:.2f}–{:.2f}× with a 100 MHz card, only {:.2f}–{:.2f}× at 20 MHz, where 50 ns ticks "
      "are ≈ 5e-3 rad of phase at the fitted crossings and a single turnaround's fit cannot "
      "average that away.\n",
      EstimatorSettings{}.skip, EstimatorSettings{}.fit, j_lo, j_hi, j100_lo, j100_hi, j20_lo, j20_hi);
  md += fmt::format(
      "- **model** (first-order Fresnel prediction from the fitted vertex phase and curvature, "
      "with Ω_L and β learned online by recursive least squares): ratio {:.2f}–{:.2f}×, i.e. "
      "alignment time 1/{:.0f}–1/{:.0f}, at both clocks: the model needs only the vertex "
      "phase and curvature of each turnaround, which even a 20 MHz fit gives well, and learns "
      "Ω_L and β from thousands of turnarounds. What remains is not the first-order formula: with "
      "the true vertex phase, curvature and constants it explains the true steps to {} "
      "(the simulator's fresnel_rms_rel), so the error left comes from what the model is given "
      "and learns, each turnaround's fitted vertex phase and curvature and the learned Ω_L and β.\n",
      m_lo, m_hi, m_lo * m_lo, m_hi * m_hi, fresnel_range);
  if (!real.empty()) md += real_gyro_markdown(real, o);
  if (!edges.empty()) md += edge_angle_markdown(edges, rows);
  md += "\nFig. 9 (estimated vs true step per turnaround) and Figs. 10–11 (integrated error) are in "
        "the JSON of `rlgc paper --json`.\n";
  return md;
}

}  // namespace rlgc::session
