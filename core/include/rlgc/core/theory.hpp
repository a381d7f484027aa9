// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The RLG theory of the seed paper (Shim et al.) as functions; equation numbers are the
// paper's, derivations in ../shared/methods.md §1–§2 and §6.
#include <string_view>
#include <optional>

namespace rlgc {

enum class CavityShape { triangle, square };

/// "triangle" / "square"; nullopt for anything else.
std::optional<CavityShape> parse_cavity_shape(std::string_view name);
std::string_view to_string(CavityShape shape);

/// Enclosed area of a regular cavity of perimeter L: triangle √3·L²/36, square L²/16.
double cavity_area_m2(CavityShape shape, double perimeter_m);

/// K = 4A/(λL), fringes per radian of rotation ("Scf").
double scale_factor_fringes_per_rad(CavityShape shape, double perimeter_m,
                                    double wavelength_m);

/// Eq. 4: Ω_L = c·λ²·√r_sc / (32·√2·π·d_s·A). r_sc: mirror backscatter (fraction of
/// power), d_s: beam diameter.
double lockin_from_scatter_rad_per_s(double scatter_fraction, double beam_diameter_m,
                                     CavityShape shape, double perimeter_m, double wavelength_m);

/// Eq. 5: largest phase error picked up at one turnaround, Ω_L·√(8πA/(λL·Ω_d·f_d)).
double max_turnaround_error_rad(double lockin_rad_per_s, CavityShape shape, double perimeter_m,
                                double dither_peak_rate_rad_per_s, double dither_freq_hz,
                                double wavelength_m);

/// Eq. 6: angle random walk from the turnaround errors, Ω_L·√(λL/(8πA·Ω_d)).
double dither_random_walk_rad_per_rt_s(double lockin_rad_per_s, CavityShape shape,
                                       double perimeter_m, double dither_peak_rate_rad_per_s,
                                       double wavelength_m);

/// |d²ψ/dt²| at a turnaround of a sinusoidal dither: a = 2πK·Ω_d·2πf_d.
double turnaround_curvature_rad_per_s2(double k_fringes_per_rad,
                                       double dither_peak_rate_rad_per_s, double dither_freq_hz);

/// §2: first-order (Fresnel) phase step picked up passing a turnaround,
/// Δψ = −2πK·Ω_L·√(2π/a)·sin(ψ_v + β ± π/4), + at a phase minimum, − at a maximum.
double fresnel_turnaround_step_rad(double k_fringes_per_rad, double lockin_rad_per_s,
                                   double beta_rad, double vertex_phase_rad,
                                   double curvature_rad_per_s2, bool phase_minimum);

/// Vertical component of earth rate at a latitude: Ω_e·sin(La).
double earth_rate_vertical_rad_per_s(double latitude_rad);

/// Eq. 1: heading error from a gyro bias, B/(Ω_e·cos La).
double alignment_error_from_bias_rad(double bias_rad_per_s, double latitude_rad);
/// Eq. 2: heading error after aligning for T seconds with random walk RW, RW/(√T·Ω_e·cos La).
double alignment_error_from_rw_rad(double rw_rad_per_rt_s, double align_time_s,
                                   double latitude_rad);
/// Eq. 2 inverted: time to reach an accuracy, T = (RW/(δθ·Ω_e·cos La))².
double alignment_time_s(double rw_rad_per_rt_s, double accuracy_rad, double latitude_rad);

}  // namespace rlgc
