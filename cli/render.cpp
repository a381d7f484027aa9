// SPDX-License-Identifier: GPL-3.0-or-later
#include "render.hpp"

#include <cmath>

#include <fmt/format.h>

#include "rlgc/core/compensator/dither_meter.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::cli {

std::string figure(const session::Figure& f, const char* spec) {
  return f ? fmt::format(fmt::runtime(spec), *f) : fmt::format("n/a ({})", f.why_not);
}

namespace {
/// Random walks in three significant digits: a compensated walk of 5e-6 deg/√h printed to six
/// decimals kept one.
constexpr const char* kWalkSpec = "{:.3g}";
}  // namespace

void print_compensation(const session::CompensationFigures& c) {
  const CompensatorCounters& n = c.counters;
  fmt::print("estimator     {}: {} turnarounds ({} estimated), {} chatter merged, {} resets\n", to_string(c.estimator),
             n.turnarounds, n.estimated, n.chatter_merged, n.resets);
  for (const std::string& w : c.signal_warnings()) fmt::print("signal        {}\n", w);
  if (n.chatter_folded > 0) {
    fmt::print("chatter       {} comparator toggles folded (runs at one level: add hysteresis to the comparators)\n",
               n.chatter_folded);
  }
  auto deg_rth = [](const session::Figure& f) {
    return f ? session::Figure::of(rad_per_rt_s_to_deg_per_rt_h(*f)) : f;
  };
  if (c.truth) {
    const session::Figure unc = c.rw_true_rad_per_rt_s(false);
    if (!unc) {
      fmt::print("truth RW      n/a ({})\n", unc.why_not);
    } else {
      // The ratio as the reduction it is, or as the increase where compensation made it worse
      // (a short window at 20 MHz can): "0.47× lower" read as a reduction.
      const session::Figure ratio = c.rw_ratio();
      const std::string change = !ratio          ? figure(ratio)
                                 : *ratio >= 1.0 ? fmt::format("{:.2f}× lower", *ratio)
                                                 : fmt::format("{:.2f}× higher", 1.0 / *ratio);
      fmt::print("truth RW      uncompensated {}, compensated {} deg/rt-h: {}, step corr {}\n",
                 figure(deg_rth(unc), kWalkSpec), figure(deg_rth(c.rw_true_rad_per_rt_s(true)), kWalkSpec), change,
                 figure(c.truth_step_corr(), "{:.4f}"));
    }
  }
  const session::Figure unc = deg_rth(c.arw_allan_rad_per_rt_s(false));
  const session::Figure comp = deg_rth(c.arw_allan_rad_per_rt_s(true));
  if (!unc && !comp && unc.why_not == comp.why_not) {
    fmt::print("Allan ARW     n/a ({})\n", unc.why_not);
  } else {
    // Each with its 95 % interval where the fit gave one: a short record pins a small
    // compensated walk down only loosely.
    const auto with_interval = [&](const session::Figure& arw, bool compensated) {
      const session::Figure lo = deg_rth(c.arw_allan_bound_rad_per_rt_s(compensated, false));
      const session::Figure hi = deg_rth(c.arw_allan_bound_rad_per_rt_s(compensated, true));
      if (!arw || !lo || !hi) return figure(arw, kWalkSpec);
      return fmt::format("{} (95 %: {}–{})", figure(arw, kWalkSpec), figure(lo, kWalkSpec), figure(hi, kWalkSpec));
    };
    fmt::print("Allan ARW     uncompensated {}, compensated {} deg/rt-h ({} samples at {}, angle from {})\n",
               with_interval(unc, false), with_interval(comp, true), c.angle_samples, figure(c.output_rate_hz(), "{:.0f} Hz"),
               c.angle_source == AngleSource::edges
                   ? fmt::format("the edges: {} half cycles fitted, {} dropped", c.edge_angle_windows,
                                 c.edge_angle_dropped)
               : c.pickoff_times_fitted + c.pickoff_times_kept == 0
                   ? std::string("the pick-off, its stamped times")
                   : fmt::format("the pick-off: {} times fitted over neighbouring periods, {} kept as stamped",
                                 c.pickoff_times_fitted, c.pickoff_times_kept));
  }
  if (const session::Figure lockin = c.learned_lockin_rad_per_s(); lockin) {
    fmt::print("lock-in       learned Ω_L {:.5f} deg/s, β {} rad\n", rad_per_s_to_deg_per_s(*lockin),
               figure(c.learned_beta_rad(), "{:.4f}"));
  } else if (c.model_turnarounds_learned > 0) {
    fmt::print("lock-in       n/a ({})\n", lockin.why_not);
  }
  if (c.model_health) {
    const auto& h = *c.model_health;
    std::string harm;
    for (std::size_t i = 0; i < h.harmonics.size(); ++i) harm += fmt::format(", h{} {:.3f}", i + 2, h.harmonics[i]);
    fmt::print("model health  {}; memory {:.0f} turnarounds{}{}\n", h.verdict(), h.memory_turnarounds,
               h.trend ? " with trend" : "", harm);
    if (h.comparator_step_taken_out && h.comparator_step_rad) {
      fmt::print("comparators   apparent step ±{:.4f} rad at every turnaround (hysteresis), taken out of the fits\n",
                 std::abs(*h.comparator_step_rad));
    }
  }
  if (c.readout) {
    const LevelPattern::Readout& r = *c.readout;
    const std::string b = r.offset_b ? fmt::format(", B {:+.4f}", *r.offset_b) : std::string();
    fmt::print("readout       quadrature error {:+.4f} rad ({:+.2f}°), comparator offsets A {:+.4f}{} of the amplitude "
               "(from {} fits, one every {} pick-offs)\n",
               r.quadrature_error_rad, rad_to_deg(r.quadrature_error_rad), r.offset_a, b, c.readout_fits,
               LevelPattern::kFitEvery);
  } else if (c.angle_source == AngleSource::pickoff && c.angle_samples > 0) {
    fmt::print("readout       n/a ({})\n", c.no_readout_reason());
  }
  if (c.dither_freq_measured_hz) {
    fmt::print("dither        measured {:.3f} Hz (nominal {:.3f} Hz), {} over its last {} half cycles, peak rate {}\n",
               *c.dither_freq_measured_hz, c.dither_freq_nominal_hz,
               c.dither_freq_recent_hz ? fmt::format("{:.3f} Hz", *c.dither_freq_recent_hz) : std::string("n/a"),
               DitherMeter::kRecentIntervals,
               c.dither_peak_rate_measured_rad_per_s
                   ? fmt::format("{:.2f} deg/s", rad_per_s_to_deg_per_s(*c.dither_peak_rate_measured_rad_per_s))
                   : std::string("n/a"));
  }
  for (const std::string& w : c.angle_warnings()) fmt::print("angle         {}\n", w);
  const session::Figure t_unc = c.alignment_time_s(false);
  const session::Figure t_comp = c.alignment_time_s(true);
  if (!t_unc && !t_comp) {
    fmt::print("alignment     n/a ({})\n", t_unc.why_not);
  } else {
    fmt::print("alignment     {} uncompensated, {} compensated\n", figure(t_unc, "{:.1f} s"), figure(t_comp, "{:.1f} s"));
  }
}

void print_simulator(const session::SimulatorFigures& s) {
  fmt::print("random walk   true {:.5f} deg/rt-h, eq. 6 {:.5f} deg/rt-h\n",
             rad_per_rt_s_to_deg_per_rt_h(s.truth.rw_rad_per_rt_s), rad_per_rt_s_to_deg_per_rt_h(s.rw_theory_rad_per_rt_s));
  fmt::print("turnaround    error RMS {:.4g} rad, first-order Fresnel residual {:.2f} %\n", s.truth.step_rms_rad,
             100.0 * s.truth.fresnel_rms_rel);
}

void print_notes(const session::SessionStart& start) {
  for (const std::string& n : start.notes) fmt::print(stderr, "rlgc: {}\n", n);
}

void print_run_notes(const session::SessionSummary& summary, std::size_t noted) {
  for (std::size_t i = noted; i < summary.notes.size(); ++i) fmt::print("note          {}\n", summary.notes[i]);
}

void print_recording(const session::RecordingFigures& r, std::uint64_t events) {
  fmt::print("recording     {} ({} bytes in {} file{}, {:.3f} bytes/event, {} chunks, {} events dropped, "
             "recorder queue max {} events)\n",
             r.path, r.bytes, r.files, r.files == 1 ? "" : "s",
             events > 0 ? static_cast<double>(r.bytes) / static_cast<double>(events) : 0.0, r.chunks, r.events_dropped,
             r.max_queue_events);
  if (r.turnaround_rows > 0 || r.turnaround_rows_dropped > 0) {
    fmt::print("turnarounds   {} rows of the turnaround table in the recording{} (rlgc turnarounds {})\n",
               r.turnaround_rows,
               r.turnaround_rows_dropped > 0 ? fmt::format(", {} dropped (disk too slow)", r.turnaround_rows_dropped)
                                             : std::string(),
               r.path);
  }
}

}  // namespace rlgc::cli
