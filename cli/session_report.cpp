#include "session_report.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::cli {
namespace {

nlohmann::json curve_json(const AllanResult& r) {
  nlohmann::json tau = nlohmann::json::array();
  nlohmann::json dev = nlohmann::json::array();
  for (const AllanPoint& p : r.curve) {
    tau.push_back(p.tau_s);
    dev.push_back(rad_per_s_to_deg_per_h(p.oadev));
  }
  return {{"tau_s", tau}, {"oadev_deg_per_h", dev}};
}

}  // namespace

nlohmann::json compensation_report(const GyroSession& s, const GyroCompensator& g,
                                   const ReportContext& ctx) {
  const CompensatorCounters& n = g.counters();
  nlohmann::json j;
  j["estimator"] = std::string(to_string(g.config().estimator.kind));
  j["turnarounds_detected"] = n.turnarounds;
  j["turnarounds_estimated"] = n.estimated;
  j["chatter_merged"] = n.chatter_merged;
  j["chatter_passes"] = n.chatter_passes;
  j["resets"] = n.resets;
  j["lost_edges"] = g.decoder().lost_edges();
  // How long after a turnaround its correction is known: `skip + fit` crossings later.
  double latency_sum = 0.0;
  double latency_max = 0.0;
  for (const TurnaroundRecord& t : s.turns) {
    latency_sum += t.known_at_s - t.time_s;
    latency_max = std::max(latency_max, t.known_at_s - t.time_s);
  }
  j["correction_latency_mean_us"] = s.turns.empty() ? 0.0 : 1e6 * latency_sum / static_cast<double>(s.turns.size());
  j["correction_latency_max_us"] = 1e6 * latency_max;

  if (!s.truth.empty()) {
    const TruthComparison c = compare_with_truth(s.turns, s.truth, ctx.k_fringes_per_rad, ctx.dither_freq_hz);
    j["rw_true_uncompensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(c.rw_uncompensated_rad_per_rt_s);
    j["rw_true_compensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(c.rw_compensated_rad_per_rt_s);
    j["rw_ratio"] = c.rw_compensated_rad_per_rt_s > 0.0
                        ? c.rw_uncompensated_rad_per_rt_s / c.rw_compensated_rad_per_rt_s
                        : 0.0;
    j["step_corr"] = c.step_corr;
    j["step_slope"] = c.step_slope;
    j["turnarounds_matched"] = c.matched;
  }
  // Figures describe the steady state: the model's learning phase is left out of both.
  const double steady_s = learning_end_s(s.turns);
  j["learning_s"] = steady_s;
  const AllanResult unc = allan_of_angles(s.angles, ctx.k_fringes_per_rad, false, steady_s);
  const AllanResult comp = allan_of_angles(s.angles, ctx.k_fringes_per_rad, true, steady_s);
  j["angle_samples"] = s.angles.size();
  j["output_rate_hz"] = unc.tau0_s > 0.0 ? 1.0 / unc.tau0_s : 0.0;
  j["arw_allan_uncompensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(unc.noise.arw);
  j["arw_allan_compensated_deg_rth"] = rad_per_rt_s_to_deg_per_rt_h(comp.noise.arw);
  j["arw_at_1s_uncompensated_deg_rth"] = rad_per_s_to_deg_per_h(unc.noise.sigma_at_1s) / 60.0;
  j["arw_at_1s_compensated_deg_rth"] = rad_per_s_to_deg_per_h(comp.noise.sigma_at_1s) / 60.0;
  j["bias_instability_uncompensated_deg_per_h"] = rad_per_s_to_deg_per_h(unc.noise.bias_instability);
  j["bias_instability_compensated_deg_per_h"] = rad_per_s_to_deg_per_h(comp.noise.bias_instability);
  j["allan_uncompensated"] = curve_json(unc);
  j["allan_compensated"] = curve_json(comp);
  if (g.model().samples() > 0) {
    j["lockin_estimated_dps"] = rad_per_s_to_deg_per_s(g.model().lockin_rad_per_s());
    j["beta_estimated_rad"] = g.model().beta_rad();
  } else {  // the paper estimator does not fit what the model learns from
    j["lockin_estimated_dps"] = nullptr;
    j["beta_estimated_rad"] = nullptr;
  }
  j["model_turnarounds_learned"] = g.model().samples();
  auto align = [&](double arw) {
    return arw > 0.0 ? alignment_time_s(arw, ctx.accuracy_rad, ctx.latitude_rad) : 0.0;
  };
  j["alignment_time_uncompensated_s"] = align(unc.noise.arw);
  j["alignment_time_compensated_s"] = align(comp.noise.arw);
  return j;
}

nlohmann::json truth_json(const GyroSession& s, const sim::GyroParams& p, double duration_s) {
  const double k = p.k_fringes_per_rad();
  const TruthSummary truth = summarize_truth(s.truth, k, p.dither_freq_hz);
  const double rw_theory = dither_random_walk_rad_per_rt_s(p.lockin_rad_per_s(), p.shape,
                                                           p.perimeter_m, p.dither_amp_rad_per_s(),
                                                           p.wavelength_m);
  return {{"events", s.events},
          {"turnarounds", truth.turnarounds},
          {"duration_s", duration_s},
          {"k_fringes_per_rad", k},
          {"rw_theory_deg_rth", rad_per_rt_s_to_deg_per_rt_h(rw_theory)},
          {"rw_true_deg_rth", rad_per_rt_s_to_deg_per_rt_h(truth.rw_rad_per_rt_s)},
          {"turnaround_error_rms_rad", truth.step_rms_rad},
          {"fresnel_rms_rel", truth.fresnel_rms_rel}};
}

void print_compensation(const nlohmann::json& r) {
  fmt::print("estimator     {}: {} turnarounds ({} estimated), {} chatter merged, {} resets\n",
             r["estimator"].get<std::string>(), r["turnarounds_detected"].get<std::uint64_t>(),
             r["turnarounds_estimated"].get<std::uint64_t>(), r["chatter_merged"].get<std::uint64_t>(),
             r["resets"].get<std::uint64_t>());
  if (r.contains("rw_true_uncompensated_deg_rth")) {
    fmt::print("truth RW      uncompensated {:.6f}, compensated {:.6f} deg/rt-h: {:.2f}× lower, "
               "step corr {:.4f}\n",
               r["rw_true_uncompensated_deg_rth"].get<double>(), r["rw_true_compensated_deg_rth"].get<double>(),
               r["rw_ratio"].get<double>(), r["step_corr"].get<double>());
  }
  fmt::print("Allan ARW     uncompensated {:.6f}, compensated {:.6f} deg/rt-h ({} samples at {:.0f} Hz)\n",
             r["arw_allan_uncompensated_deg_rth"].get<double>(), r["arw_allan_compensated_deg_rth"].get<double>(),
             r["angle_samples"].get<std::size_t>(), r["output_rate_hz"].get<double>());
  if (!r["lockin_estimated_dps"].is_null()) {
    fmt::print("lock-in       learned Ω_L {:.5f} deg/s, β {:.4f} rad\n", r["lockin_estimated_dps"].get<double>(),
               r["beta_estimated_rad"].get<double>());
  }
  fmt::print("alignment     {:.1f} s uncompensated, {:.1f} s compensated\n",
             r["alignment_time_uncompensated_s"].get<double>(), r["alignment_time_compensated_s"].get<double>());
}

}  // namespace rlgc::cli
