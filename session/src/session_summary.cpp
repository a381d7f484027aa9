// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/session_summary.hpp"

#include <fmt/format.h>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::session {
namespace {

/// Writes a figure under `key`: its value, or null and the reason under "not_measured".
void put(nlohmann::json& j, const char* key, const Figure& f) {
  if (f) {
    j[key] = *f;
  } else {
    j[key] = nullptr;
    j["not_measured"][key] = f.why_not;
  }
}

/// The figure in other units (the value converted, the reason kept).
template <typename Convert>
Figure converted(const Figure& f, Convert convert) {
  return f ? Figure::of(convert(*f)) : f;
}

nlohmann::json curve_json(const AllanResult& r) {
  nlohmann::json tau = nlohmann::json::array();
  nlohmann::json dev = nlohmann::json::array();
  nlohmann::json lo = nlohmann::json::array();
  nlohmann::json hi = nlohmann::json::array();
  for (const AllanPoint& p : r.curve) {
    tau.push_back(p.tau_s);
    dev.push_back(rad_per_s_to_deg_per_h(p.oadev));
    lo.push_back(rad_per_s_to_deg_per_h(p.oadev_lo));
    hi.push_back(rad_per_s_to_deg_per_h(p.oadev_hi));
  }
  return {{"tau_s", tau}, {"oadev_deg_per_h", dev}, {"oadev_lo_deg_per_h", lo}, {"oadev_hi_deg_per_h", hi}};
}

const char* kNoWhiteRateTerm = "the Allan curve gave no white-rate (τ^-½) term";
const char* kUnbounded = "no finite 95 % bound: the fit leaves its τ^-½ term too uncertain";
const char* kNoAngles = "fewer than 8 dither-free angle samples (a run shorter than a few dither cycles, or no turnarounds)";
const char* kNoEdgeAngles =
    "no dither-free angle from the edges: too few turnarounds at the dither frequency to measure it (64 needed)";

}  // namespace

const char* CompensationFigures::no_angles_reason() const {
  return angle_source == AngleSource::edges && edge_angle_windows == 0 ? kNoEdgeAngles : kNoAngles;
}

std::string CompensationFigures::no_readout_reason() const {
  if (angle_source == AngleSource::edges && readout_fits == 0) {
    return "learned around the pick-offs; none came (no pick-off wired), the angle comes from the edges";
  }
  return fmt::format("{} of the {} fits needed (one every {} pick-offs with {} clean crossings on each side)",
                     readout_fits, LevelPattern::kMinFits, LevelPattern::kFitEvery, LevelPattern::kSideCrossings);
}

Figure CompensationFigures::output_rate_hz() const {
  const double tau0 = allan_uncompensated.tau0_s;
  return tau0 > 0.0 ? Figure::of(1.0 / tau0) : Figure::missing(no_angles_reason());
}

namespace {
std::string no_lockin_reason(std::uint64_t turnarounds_learned) {
  if (turnarounds_learned == 0) return "the estimator fits no step the lock-in model can learn from";
  return fmt::format("not learned yet: {} turnarounds seen, the model has not solved for its constants", turnarounds_learned);
}
}  // namespace

std::vector<std::string> CompensationFigures::signal_warnings() const {
  std::vector<std::string> out;
  // A real gyro loses an edge now and then (ticks that collide, a noisy comparator); lost
  // edges outnumbering the turnarounds mean the inputs do not form an A/B quadrature pair at
  // all, and the figures then describe nothing.
  constexpr std::uint64_t kLostEdgesWorthSaying = 100;
  if (lost_edges >= kLostEdgesWorthSaying && lost_edges > counters.turnarounds) {
    out.push_back(fmt::format("{} lost edges against {} turnarounds: the inputs do not follow an A/B quadrature "
                              "sequence (a wrong --map, a missing channel, or not a gyro's beat signal)",
                              lost_edges, counters.turnarounds));
  }
  // A dithered gyro turns round 2·f_d times a second, every few hundred edges: thousands of
  // edges and not one turnaround is not a dithered gyro's beat as mapped.
  constexpr std::uint64_t kEdgesWithoutTurnaroundWorthSaying = 10000;
  if (counters.turnarounds == 0 && counters.edges >= kEdgesWithoutTurnaroundWorthSaying) {
    out.push_back(fmt::format("no turnaround in {} edges: the beat never reversed as a dithered gyro's does "
                              "(a wrong --map, or a gyro without dither: nothing to compensate)",
                              counters.edges));
  }
  // The dither's frequency is measured from turnaround intervals near the nominal half period
  // (DitherMeter): a nominal far from the gyro's leaves it unmeasured, and the edge angle,
  // which fits the dither at its measured frequency, absent.
  if (dither_freq_off_nominal_hz) {
    out.push_back(fmt::format("the turnarounds show a dither of {:.1f} Hz, too far from the nominal {:.1f} Hz to be "
                              "measured (no edge angle without it): give the gyro's dither frequency "
                              "(--dither-freq {:.0f}, or its profile)",
                              *dither_freq_off_nominal_hz, dither_freq_nominal_hz, *dither_freq_off_nominal_hz));
  }
  return out;
}

Figure CompensationFigures::learned_lockin_rad_per_s() const {
  return lockin_rad_per_s ? Figure::of(*lockin_rad_per_s) : Figure::missing(no_lockin_reason(model_turnarounds_learned));
}

Figure CompensationFigures::learned_beta_rad() const {
  return beta_rad ? Figure::of(*beta_rad) : Figure::missing(no_lockin_reason(model_turnarounds_learned));
}

Figure CompensationFigures::arw_allan_rad_per_rt_s(bool compensated) const {
  const AllanResult& a = compensated ? allan_compensated : allan_uncompensated;
  if (a.samples == 0) return Figure::missing(no_angles_reason());
  if (!a.noise.described) return Figure::missing(a.noise.misfit_reason());
  if (!(a.noise.arw > 0.0)) return Figure::missing(kNoWhiteRateTerm);
  return Figure::of(a.noise.arw);
}

std::optional<std::string> CompensationFigures::arw_unresolved(bool compensated) const {
  const Figure arw = arw_allan_rad_per_rt_s(compensated);
  const Figure lo = arw_allan_bound_rad_per_rt_s(compensated, false);
  const Figure hi = arw_allan_bound_rad_per_rt_s(compensated, true);
  if (arw && hi.why_not == kUnbounded) {
    return fmt::format("the {} walk is not resolved: its Allan ARW {:.3g} deg/rt-h has {}",
                       compensated ? "compensated" : "uncompensated", rad_per_rt_s_to_deg_per_rt_h(*arw), kUnbounded);
  }
  if (!arw || !lo || !hi || arw_resolved(*arw, *lo, *hi)) return std::nullopt;
  return fmt::format("the {} walk is not resolved: its Allan ARW {:.3g} deg/rt-h has a 95 % bound of {:.3g}, "
                     "{:.2g}× it",
                     compensated ? "compensated" : "uncompensated", rad_per_rt_s_to_deg_per_rt_h(*arw),
                     rad_per_rt_s_to_deg_per_rt_h(*hi), *hi / *arw);
}

namespace {
/// A smooth dither's uncompensated walk shows above the edges' angle noise within
/// milliseconds (that noise, 0.25–0.45 deg/h at τ₀ on the virtual gyro's dither, meets a walk
/// of 10⁻³ deg/√h at τ = 3Q²/N² ≈ 10⁻⁴ s). A record this long whose uncompensated walk does not show
/// either has an angle that is noisy, not short (docs/independent-simulator.md, "A dither
/// drawn once a cycle").
constexpr double kRecordLongEnoughForAnyWalk_s = 1.0;
constexpr const char* kPickoffRemedy =
    "a pick-off is wired: --angle-from pickoff takes the angle at the dither's zeros instead, free of what the "
    "dither's fit leaves (docs/independent-simulator.md)";
}  // namespace

std::vector<std::string> CompensationFigures::angle_warnings() const {
  std::vector<std::string> out;
  const Figure unc = arw_allan_rad_per_rt_s(false);
  const Figure comp = arw_allan_rad_per_rt_s(true);
  const bool shown = unc && !arw_unresolved(false);
  const auto walk_hidden = [&](bool compensated, const Figure& arw) {
    return !(compensated ? allan_compensated : allan_uncompensated).noise.described ||
           arw.why_not == kNoWhiteRateTerm || arw_unresolved(compensated);
  };
  const bool hidden = walk_hidden(true, comp);
  const AllanResult& a = allan_compensated;
  if (!hidden || a.curve.empty()) return out;
  const AllanPoint& first = a.curve.front();
  const double record_s = static_cast<double>(a.samples) * a.tau0_s;
  const bool pickoff_wired = angle_source == AngleSource::edges && readout_fits > 0;
  if (!shown) {
    // Neither walk shows: with a pick-off wired, over a record long enough for any smooth
    // dither's, the edges' fit is what hides them (a dither whose amplitude is drawn once a
    // cycle: 150–2800 deg/h at τ₀, measured).
    if (walk_hidden(false, unc) && pickoff_wired && record_s >= kRecordLongEnoughForAnyWalk_s) {
      out.push_back(fmt::format("neither walk shows above the angle's white noise ({:.3g} deg/h at τ = {:.3g} s, "
                                "from the edges: the dither moves more roughly than their fit follows); {}",
                                rad_per_s_to_deg_per_h(first.oadev), first.tau_s, kPickoffRemedy));
    }
    return out;
  }
  // White angle noise Q (AVAR ⊃ 3Q²/τ², or from the first point where the fit gave none) and
  // a walk N are equal at τ = 3Q²/N². Where that lies within the record, the record is short,
  // not the angle noisy, and the alignment time's reason says enough.
  const double q_sq3 = a.noise.quantization > 0.0 ? 3.0 * a.noise.quantization * a.noise.quantization
                                                  : first.oadev * first.oadev * first.tau_s * first.tau_s;
  const std::optional<double> crossing_s = comp ? std::optional<double>(q_sq3 / (*comp * *comp)) : std::nullopt;
  if (crossing_s && *crossing_s < record_s) return out;
  std::string remedy;
  if (pickoff_wired) {
    remedy = kPickoffRemedy;
  } else if (crossing_s) {
    remedy = fmt::format("a walk of the estimated {:.2g} deg/rt-h would show above it after ≈ {:.0f} s; the record "
                         "is {:.0f} s",
                         rad_per_rt_s_to_deg_per_rt_h(*comp), *crossing_s, record_s);
  } else {
    remedy = "a longer record shows it";
  }
  out.push_back(fmt::format("the compensated walk lies under the angle's white noise ({:.3g} deg/h at τ = {:.3g} s, "
                            "from {}); {}",
                            rad_per_s_to_deg_per_h(first.oadev), first.tau_s,
                            angle_source == AngleSource::edges ? "the edges" : "the pick-off", remedy));
  return out;
}

Figure CompensationFigures::arw_allan_bound_rad_per_rt_s(bool compensated, bool upper) const {
  const Figure arw = arw_allan_rad_per_rt_s(compensated);
  if (!arw) return arw;
  const NoiseTerms& n = (compensated ? allan_compensated : allan_uncompensated).noise;
  if (!(n.arw_hi > 0.0)) return Figure::missing("the Allan fit gave no variance for its τ^-½ term");
  if (std::isinf(n.arw_hi)) return Figure::missing(kUnbounded);
  return Figure::of(upper ? n.arw_hi : n.arw_lo);
}

namespace {
constexpr const char* kNoTruth = "no truth: not a simulated source";
constexpr const char* kNoneMatched = "no turnaround matched to the truth outside the model's learning phase";
/// A correlation and a slope need this many matched turnarounds to mean anything.
constexpr std::size_t kMinMatchedForCorrelation = 3;

/// A figure of the truth comparison, once it has matched at least `min_matched` turnarounds.
Figure from_truth(const std::optional<TruthComparison>& truth, std::size_t min_matched,
                  double TruthComparison::*field) {
  if (!truth) return Figure::missing(kNoTruth);
  if (truth->matched == 0) return Figure::missing(kNoneMatched);
  if (truth->matched < min_matched) {
    return Figure::missing(fmt::format("{} turnarounds matched to the truth, fewer than the {} it needs",
                                       truth->matched, min_matched));
  }
  return Figure::of((*truth).*field);
}
}  // namespace

Figure CompensationFigures::rw_true_rad_per_rt_s(bool compensated) const {
  return from_truth(truth, 1, compensated ? &TruthComparison::rw_compensated_rad_per_rt_s
                                          : &TruthComparison::rw_uncompensated_rad_per_rt_s);
}

Figure CompensationFigures::truth_step_corr() const {
  return from_truth(truth, kMinMatchedForCorrelation, &TruthComparison::step_corr);
}

Figure CompensationFigures::truth_step_slope() const {
  return from_truth(truth, kMinMatchedForCorrelation, &TruthComparison::step_slope);
}

Figure CompensationFigures::rw_ratio() const {
  const Figure compensated = rw_true_rad_per_rt_s(true);
  if (!compensated) return compensated;
  if (!(*compensated > 0.0)) return Figure::missing("no compensated random walk");
  return Figure::of(truth->rw_uncompensated_rad_per_rt_s / truth->rw_compensated_rad_per_rt_s);
}

Figure CompensationFigures::alignment_time_s(bool compensated) const {
  const Figure arw = arw_allan_rad_per_rt_s(compensated);
  if (!arw) return Figure::missing("no Allan ARW");
  // An INS engineer reads the alignment time as the answer: not from a walk the record
  // does not pin down.
  if (const auto why = arw_unresolved(compensated)) return Figure::missing(*why);
  return Figure::of(rlgc::alignment_time_s(*arw, accuracy_rad, latitude_rad));
}

nlohmann::json CompensationFigures::to_json() const {
  nlohmann::json j;
  j["estimator"] = std::string(to_string(estimator));
  j["turnarounds_detected"] = counters.turnarounds;
  j["turnarounds_estimated"] = counters.estimated;
  j["chatter_merged"] = counters.chatter_merged;
  j["chatter_passes"] = counters.chatter_passes;
  j["chatter_folded"] = counters.chatter_folded;
  j["resets"] = counters.resets;
  j["lost_edges"] = lost_edges;
  std::vector<std::string> warnings = signal_warnings();
  for (std::string& w : angle_warnings()) warnings.push_back(std::move(w));
  if (!warnings.empty()) j["warnings"] = warnings;
  const char* no_turns = "no turnaround was found";
  put(j, "correction_latency_mean_us", latency_mean_us ? Figure::of(*latency_mean_us) : Figure::missing(no_turns));
  put(j, "correction_latency_max_us", latency_max_us ? Figure::of(*latency_max_us) : Figure::missing(no_turns));
  if (truth) {
    put(j, "rw_true_uncompensated_deg_rth", converted(rw_true_rad_per_rt_s(false), rad_per_rt_s_to_deg_per_rt_h));
    put(j, "rw_true_compensated_deg_rth", converted(rw_true_rad_per_rt_s(true), rad_per_rt_s_to_deg_per_rt_h));
    put(j, "rw_ratio", rw_ratio());
    put(j, "step_corr", truth_step_corr());
    put(j, "step_slope", truth_step_slope());
    j["turnarounds_matched"] = truth->matched;
  }
  j["learning_s"] = learning_s;
  j["angle_samples"] = angle_samples;
  j["angle_source"] = std::string(to_string(angle_source));
  if (angle_source == AngleSource::edges) {
    j["edge_angle"] = {{"windows_fitted", edge_angle_windows},
                       {"windows_dropped", edge_angle_dropped},
                       {"windows_from_cache", edge_angle_from_cache}};
  } else {
    j["pickoff_angle"] = {{"times_fitted", pickoff_times_fitted}, {"times_kept_as_stamped", pickoff_times_kept}};
  }
  if (readout) {
    j["readout"] = {{"quadrature_error_rad", readout->quadrature_error_rad},
                    {"comparator_offset_a", readout->offset_a},
                    {"pattern_fits", readout_fits}};
    put(j["readout"], "comparator_offset_b",
        readout->offset_b ? Figure::of(*readout->offset_b) : Figure::missing("one comparator: no B"));
  } else {
    put(j, "readout", Figure::missing(no_readout_reason()));
  }
  put(j, "output_rate_hz", output_rate_hz());
  const Figure arw_unc = arw_allan_rad_per_rt_s(false);
  const Figure arw_comp = arw_allan_rad_per_rt_s(true);
  put(j, "arw_allan_uncompensated_deg_rth", converted(arw_unc, rad_per_rt_s_to_deg_per_rt_h));
  put(j, "arw_allan_compensated_deg_rth", converted(arw_comp, rad_per_rt_s_to_deg_per_rt_h));
  for (const bool compensated : {false, true}) {
    for (const bool upper : {false, true}) {
      const std::string key = fmt::format("arw_allan_{}_{}_deg_rth", compensated ? "compensated" : "uncompensated",
                                          upper ? "hi" : "lo");
      put(j, key.c_str(), converted(arw_allan_bound_rad_per_rt_s(compensated, upper), rad_per_rt_s_to_deg_per_rt_h));
    }
  }
  auto at_1s = [](const AllanResult& a) {
    return a.noise.sigma_at_1s > 0.0 ? Figure::of(rad_per_s_to_deg_per_h(a.noise.sigma_at_1s) / 60.0)
                                     : Figure::missing("the Allan curve does not reach τ = 1 s");
  };
  put(j, "arw_at_1s_uncompensated_deg_rth", at_1s(allan_uncompensated));
  put(j, "arw_at_1s_compensated_deg_rth", at_1s(allan_compensated));
  auto bias = [](const AllanResult& a) {
    return a.noise.bias_instability > 0.0 ? Figure::of(rad_per_s_to_deg_per_h(a.noise.bias_instability))
                                          : Figure::missing("no Allan curve to read a flicker floor from");
  };
  put(j, "bias_instability_uncompensated_deg_per_h", bias(allan_uncompensated));
  put(j, "bias_instability_compensated_deg_per_h", bias(allan_compensated));
  j["allan_uncompensated"] = curve_json(allan_uncompensated);
  j["allan_compensated"] = curve_json(allan_compensated);
  nlohmann::json t = nlohmann::json::array(), u = nlohmann::json::array(), c = nlohmann::json::array();
  for (const auto& p : angle_series) {
    t.push_back(p[0]);
    u.push_back(p[1]);
    c.push_back(p[2]);
  }
  j["angle_series"] = {{"time_s", t}, {"uncompensated_deg", u}, {"compensated_deg", c}};
  const Figure lockin = learned_lockin_rad_per_s();
  put(j, "lockin_estimated_dps", converted(lockin, rad_per_s_to_deg_per_s));
  put(j, "beta_estimated_rad", learned_beta_rad());
  j["model_turnarounds_learned"] = model_turnarounds_learned;
  if (model_health) {
    const ModelHealthFigures& h = *model_health;
    j["model_health"] = {{"verdict", h.verdict()},
                         {"learning", h.learning},
                         {"consistent", h.consistent},
                         {"blended", h.blended},
                         {"fallback", h.fallback},
                         {"memory_turnarounds", h.memory_turnarounds},
                         {"trend", h.trend},
                         {"harmonics_relative", h.harmonics},
                         {"comparator_step_taken_out", h.comparator_step_taken_out}};
    put(j["model_health"], "mean_model_weight",
        h.mean_weight ? Figure::of(*h.mean_weight) : Figure::missing("no turnaround had the model's step applied yet"));
    put(j["model_health"], "comparator_step_rad",
        h.comparator_step_rad ? Figure::of(*h.comparator_step_rad) : Figure::missing("fewer than two clean turnarounds"));
  }
  j["dither_freq_nominal_hz"] = dither_freq_nominal_hz;
  const char* few = "too few turnarounds to measure the dither";
  put(j, "dither_freq_measured_hz", dither_freq_measured_hz ? Figure::of(*dither_freq_measured_hz) : Figure::missing(few));
  put(j, "dither_freq_recent_hz", dither_freq_recent_hz ? Figure::of(*dither_freq_recent_hz) : Figure::missing(few));
  put(j, "dither_peak_rate_measured_deg_per_s",
      dither_peak_rate_measured_rad_per_s ? Figure::of(rad_per_s_to_deg_per_s(*dither_peak_rate_measured_rad_per_s))
                                          : Figure::missing(few));
  put(j, "alignment_time_uncompensated_s", alignment_time_s(false));
  put(j, "alignment_time_compensated_s", alignment_time_s(true));
  return j;
}

nlohmann::json GyroSummary::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  if (simulator) {
    const SimulatorFigures& s = *simulator;
    j = {{"turnarounds", s.truth.turnarounds},
         {"duration_s", s.duration_s},
         {"k_fringes_per_rad", s.k_fringes_per_rad},
         {"rw_theory_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.rw_theory_rad_per_rt_s)},
         {"rw_true_deg_rth", rad_per_rt_s_to_deg_per_rt_h(s.truth.rw_rad_per_rt_s)},
         {"turnaround_error_rms_rad", s.truth.step_rms_rad},
         {"fresnel_rms_rel", s.truth.fresnel_rms_rel}};
  }
  if (!compensations.empty()) {
    nlohmann::json first = compensations.front().to_json();
    if (j.contains("not_measured") && first.contains("not_measured")) first["not_measured"].update(j["not_measured"]);
    j.update(first);
  }
  j["serial"] = serial;
  j["events"] = events;
  if (compensations.size() > 1) {
    j["compensators"] = nlohmann::json::array();
    for (const CompensationFigures& c : compensations) {
      nlohmann::json cj = c.to_json();
      cj["name"] = c.compensator;
      j["compensators"].push_back(cj);
    }
  }
  return j;
}

nlohmann::json SessionSummary::to_json() const {
  nlohmann::json j;
  j["source"] = {{"kind", source_kind}, {"identity", source_identity}, {"description", description}};
  j["ended"] = ended;
  if (!source_end.empty()) j["source_end"] = source_end;
  j["events"] = events;
  j["gaps"] = gaps;
  j["wall_time_s"] = wall_time_s;
  j["card_time_s"] = card_time_s;
  j["cpu_s"] = cpu_s;
  j["cpu_percent_of_one_core"] = cpu_percent_of_one_core();
  j["max_rss_mb"] = max_rss_mb;
  if (pacing_max_lag_s) j["pacing_max_lag_s"] = *pacing_max_lag_s;
  if (snapshot_max_gap_s) {
    j["snapshot_interval_s"] = *snapshot_interval_s;
    j["snapshot_max_gap_s"] = *snapshot_max_gap_s;
  }
  if (usb) {
    const UsbFigures& u = *usb;
    j["usb"] = {{"transfers", u.transfers},
                {"packets", u.packets},
                {"heartbeats", u.heartbeats},
                {"lost_packets", u.lost_packets},
                {"device_overflows", u.device_overflows},
                {"bad_packets", u.bad_packets},
                {"host_overruns", u.host_overruns},
                {"max_handoff_depth_transfers", u.max_handoff_depth_transfers},
                {"stalls", u.stalls},
                {"reconnects", u.reconnects}};
  }
  if (recording) {
    const RecordingFigures& r = *recording;
    j["recording"] = {{"path", r.path},
                      {"bytes", r.bytes},
                      {"chunks", r.chunks},
                      {"files", r.files},
                      {"events_written", r.events_written},
                      {"events_dropped", r.events_dropped},
                      {"max_queue_events", r.max_queue_events},
                      {"turnaround_rows", r.turnaround_rows},
                      {"turnaround_rows_dropped", r.turnaround_rows_dropped}};
    if (!r.error.empty()) j["recording"]["error"] = r.error;
  }
  if (file) {
    const FileFigures& f = *file;
    j["file"] = {{"format", f.format}, {"end", f.end_reason}, {"chunks_bad", f.chunks_bad}, {"problems", f.problems},
                 {"overflows", f.overflows}, {"unmapped_records", f.unmapped_records}};
  }
  j["gyros"] = nlohmann::json::array();
  for (const GyroSummary& g : gyros) j["gyros"].push_back(g.to_json());
  j["notes"] = notes;
  return j;
}

std::string CompensationFigures::ModelHealthFigures::verdict() const {
  const std::uint64_t applied = consistent + blended + fallback;
  if (applied == 0) return "still learning";
  const double off = static_cast<double>(blended + fallback) / static_cast<double>(applied);
  // Below this share of turnarounds, a disagreement is the statistics' own noise.
  constexpr double kNoticeableShare = 0.05;
  if (off < kNoticeableShare) return "consistent";
  return fmt::format("the model disagreed with the fitted steps at {:.0f} % of turnarounds: blended with the fits at "
                     "{:.0f} %, fell back to the shrunk fit at {:.0f} % (mean model weight {})",
                     100.0 * off, 100.0 * static_cast<double>(blended) / static_cast<double>(applied),
                     100.0 * static_cast<double>(fallback) / static_cast<double>(applied), mean_weight ? fmt::format("{:.2f}", *mean_weight) : std::string("n/a"));
}

}  // namespace rlgc::session
