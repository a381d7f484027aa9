// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc theory: the paper's closed-form results for one gyro.
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/core/defaults.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::cli {
namespace {

struct TheoryOptions {
  double length_m = defaults::kPerimeter_m;
  std::string shape = "triangle";
  double lockin_deg_per_s = defaults::kLockin_deg_per_s;
  double dither_freq_hz = defaults::kDitherFreq_hz;
  double dither_amp_deg_per_s = defaults::kDitherPeakRate_deg_per_s;
  double wavelength_m = kHeNeWavelength_m;
  double scatter = 0.0;
  double beam_diameter_m = 0.0;
  double accuracy_mil = defaults::kAlignmentAccuracy_mil;
  double latitude_deg = defaults::kLatitude_deg;
  std::string json_path;
};

void run_theory(const CLI::App& app, const TheoryOptions& o) {
  auto check_positive = [&](const char* flag, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) throw UsageError(fmt::format("{} must be > 0 (got {})", flag, v));
  };
  check_positive("--length", o.length_m);
  check_positive("--lockin", o.lockin_deg_per_s);
  check_positive("--dither-freq", o.dither_freq_hz);
  check_positive("--dither-amp", o.dither_amp_deg_per_s);
  check_positive("--wavelength", o.wavelength_m);
  check_positive("--accuracy", o.accuracy_mil);
  if (!(std::abs(o.latitude_deg) < 90.0)) {
    throw UsageError(fmt::format("--latitude must be within (-90, 90) deg (got {})", o.latitude_deg));
  }
  if (o.dither_amp_deg_per_s <= o.lockin_deg_per_s) {
    throw UsageError("--dither-amp must exceed --lockin");
  }
  const bool have_scatter = app.count("--scatter") + app.count("--beam-diameter") > 0;
  if (have_scatter) {
    check_positive("--scatter", o.scatter);
    check_positive("--beam-diameter", o.beam_diameter_m);
  }
  const auto shape = parse_cavity_shape(o.shape);
  if (!shape) throw UsageError(fmt::format("--shape must be triangle or square (got '{}')", o.shape));
  auto json = open_json("--json", o.json_path);

  const double area = cavity_area_m2(*shape, o.length_m);
  const double k = scale_factor_fringes_per_rad(*shape, o.length_m, o.wavelength_m);
  const double lockin = have_scatter ? lockin_from_scatter_rad_per_s(o.scatter, o.beam_diameter_m,
                                                                      *shape, o.length_m, o.wavelength_m)
                                     : deg_per_s_to_rad_per_s(o.lockin_deg_per_s);
  const double dither = deg_per_s_to_rad_per_s(o.dither_amp_deg_per_s);
  const double err_max = max_turnaround_error_rad(lockin, *shape, o.length_m, dither,
                                                  o.dither_freq_hz, o.wavelength_m);
  const double rw = dither_random_walk_rad_per_rt_s(lockin, *shape, o.length_m, dither, o.wavelength_m);
  const double lat = deg_to_rad(o.latitude_deg);
  const double accuracy = o.accuracy_mil * kMil_rad;
  const double t_align = alignment_time_s(rw, accuracy, lat);

  fmt::print("cavity        {} L = {} m, A = {:.6g} m², λ = {} nm\n", o.shape, o.length_m, area,
             o.wavelength_m * 1e9);
  fmt::print("scale factor  K = {:.1f} fringes/rad ({:.4f} arcsec/fringe)\n", k, kArcsecPerRad / k);
  fmt::print("lock-in       Ω_L = {:.5g} deg/s{}\n", rad_per_s_to_deg_per_s(lockin),
             have_scatter ? " (eq. 4, from scatter and beam diameter)" : " (given)");
  fmt::print("eq. 5         max turnaround error = {:.5g} rad ({:.4g} arcsec of rotation)\n",
             err_max, err_max / (kTwoPi * k) * kArcsecPerRad);
  fmt::print("eq. 6         dither random walk = {:.5g} deg/rt-h ({:.4g} rad/rt-s)\n",
             rad_per_rt_s_to_deg_per_rt_h(rw), rw);
  fmt::print("eqs. 1-2      alignment to {} mil at latitude {} deg:\n", o.accuracy_mil, o.latitude_deg);
  nlohmann::json reductions = nlohmann::json::array();
  for (const double factor : {1.0, 2.0, 3.0}) {
    const double t = alignment_time_s(rw / factor, accuracy, lat);
    fmt::print("                RW/{:.0f} = {:.5g} deg/rt-h -> T = {:.1f} s ({:.1f} min)\n", factor,
               rad_per_rt_s_to_deg_per_rt_h(rw / factor), t, t / 60.0);
    reductions.push_back({{"rw_reduction", factor}, {"alignment_time_s", t}});
  }
  if (json) {
    json->write({{"shape", o.shape},
                 {"length_m", o.length_m},
                 {"area_m2", area},
                 {"k_fringes_per_rad", k},
                 {"lockin_dps", rad_per_s_to_deg_per_s(lockin)},
                 {"max_turnaround_error_rad", err_max},
                 {"rw_theory_deg_rth", rad_per_rt_s_to_deg_per_rt_h(rw)},
                 {"accuracy_mil", o.accuracy_mil},
                 {"latitude_deg", o.latitude_deg},
                 {"alignment_time_s", t_align},
                 {"alignment_with_reduced_rw", reductions}});
  }
}

}  // namespace

void register_theory(CLI::App& app) {
  auto options = std::make_shared<TheoryOptions>();
  CLI::App* sub = app.add_subcommand(
      "theory", "Closed-form lock-in results of the paper: eqs. 4-6 and alignment time (eqs. 1-2)");
  sub->add_option("--length", options->length_m, "cavity perimeter L (m)")->capture_default_str();
  sub->add_option("--shape", options->shape, "triangle|square")->capture_default_str();
  sub->add_option("--lockin", options->lockin_deg_per_s, "lock-in rate Ω_L (deg/s)")->capture_default_str();
  sub->add_option("--dither-freq", options->dither_freq_hz, "dither frequency (Hz)")->capture_default_str();
  sub->add_option("--dither-amp", options->dither_amp_deg_per_s, "peak dither rate (deg/s)")
      ->capture_default_str();
  sub->add_option("--wavelength", options->wavelength_m, "laser wavelength (m)")->capture_default_str();
  sub->add_option("--scatter", options->scatter,
                  "mirror backscatter r_sc (fraction); with --beam-diameter, Ω_L from eq. 4");
  sub->add_option("--beam-diameter", options->beam_diameter_m, "beam diameter d_s (m), for eq. 4");
  sub->add_option("--accuracy", options->accuracy_mil, "alignment accuracy (mil, 1/6400 turn)")
      ->capture_default_str();
  sub->add_option("--latitude", options->latitude_deg, "latitude (deg)")->capture_default_str();
  sub->add_option("--json", options->json_path, "also write the results as JSON to this file");
  sub->callback([sub, options] { run_theory(*sub, *options); });
}

}  // namespace rlgc::cli
