// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Allan deviation family (IEEE Std 1139 / 952 conventions), on phase data x (e.g. angle,
// rad) sampled every tau0_s; frequency (rate) data is integrated to phase first.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace rlgc {

struct AllanPoint {
  double tau_s = 0.0;
  std::size_t m = 0;          ///< averaging factor, τ = m·τ0
  double adev = 0.0;          ///< non-overlapping
  double oadev = 0.0;         ///< overlapping
  double mdev = 0.0;          ///< modified
  double tdev = 0.0;          ///< time deviation, τ·mdev/√3 (units of the phase)
  double hdev = 0.0;          ///< Hadamard, non-overlapping (Stable32's "Hadamard")
  double ohdev = 0.0;         ///< Hadamard, overlapping (rejects a rate ramp, as hdev)
  double edf = 0.0;           ///< equivalent degrees of freedom of oadev (white FM model)
  double oadev_lo = 0.0;      ///< 95 % confidence bounds of oadev
  double oadev_hi = 0.0;
};

/// Averaging factors 1, 2, 4, ... up to n/4 (octave), 1, 10, 100, ... (decade), or given τ.
std::vector<std::size_t> octave_factors(std::size_t n_phase);
std::vector<std::size_t> decade_factors(std::size_t n_phase);
/// Rounds each τ to the nearest m ≥ 1; drops τ too long for the data (m > (n−1)/2).
std::vector<std::size_t> factors_for_taus(std::span<const double> taus_s, double tau0_s,
                                          std::size_t n_phase);

/// Phase from frequency data: x_0 = 0, x_{i+1} = x_i + τ0·y_i.
std::vector<double> phase_from_frequency(std::span<const double> y, double tau0_s);

/// Every deviation at each factor (factors too large for the data are skipped): the
/// streaming engine (allan_stream.hpp) run once over the series. MDEV, TDEV and HDEV need
/// N ≥ 3m + 1 and are 0 below it.
std::vector<AllanPoint> allan_deviation(std::span<const double> phase, double tau0_s,
                                        std::span<const std::size_t> factors);

/// The 95 % bounds of an overlapping ADEV point from its EDF (white FM) over n phase samples.
void set_oadev_bounds(AllanPoint& point, std::size_t n_phase);

/// The regularized lower incomplete gamma function P(a, x) (series and continued fraction).
double regularized_gamma_p(double a, double x);
/// Chi-square quantile: x with P(χ²_dof ≤ x) = p, for any dof > 0.
double chi_square_quantile(double p, double dof);

/// Noise terms read off an Allan curve of rate data (units of the rate, e.g. rad/s).
struct NoiseTerms {
  /// Angle random walk N: AVAR ⊃ N²/τ, from a weighted least-squares fit of
  /// AVAR = 3Q²/τ² + N²/τ + B²·(2 ln2/π) over the curve. Unit: rate·√s.
  double arw = 0.0;
  /// The 95 % interval of N (0, 0 where N is not fitted): σ(N²) from the fit's covariance at
  /// its final weights, never taken smaller than the best single point's χ² spread (the
  /// points of an overlapping curve are correlated), as in fit_arw. Its EDF beside it.
  double arw_lo = 0.0;
  double arw_hi = 0.0;
  double arw_edf = 0.0;
  /// σ(τ = 1 s) read directly (IEEE convention ARW = σ(1 s)/60 for deg/h → deg/√h); only
  /// equals N when white rate noise dominates at 1 s.
  double sigma_at_1s = 0.0;
  double quantization = 0.0;     ///< Q: AVAR ⊃ 3Q²/τ² (white angle noise), unit: rate·s
  double bias_instability = 0.0; ///< min σ / 0.664 (flicker floor)
  /// Whether the terms describe the curve: the fit's χ² (the points taken as independent,
  /// their scatter from their EDF plus a 5 % tolerance on the curve's shape) within 5× its
  /// degrees of freedom. Where they do not, no N is read (arw 0) and the χ² says by how much.
  bool described = true;
  double misfit_chi2 = 0.0;
  double misfit_dof = 0.0;
  /// Why no N is read from a curve the terms do not describe (the summary's and the CLI's).
  [[nodiscard]] std::string misfit_reason() const;
  bool ok = false;
};

NoiseTerms fit_noise_terms(std::span<const AllanPoint> curve);

/// The angle random walk read on the τ^-½ part of a curve of rate data: AVAR = 3Q²/τ² + N²/τ
/// fitted over τ in [tau_min_s, tau_max_s] (weights edf/(2·AVAR²), AVAR from the fit's own
/// model, iterated as in fit_noise_terms), so that white angle
/// noise at short τ does not bias it. The points of an overlapping curve are correlated, so
/// the uncertainty is never taken smaller than that of the best single point (its EDF).
struct ArwFit {
  bool ok = false;
  double arw = 0.0;           ///< N, rate·√s
  double standard_error = 0.0;
  double lo = 0.0;            ///< 95 % interval of N
  double hi = 0.0;
  double quantization = 0.0;  ///< Q, rate·s
  double edf = 0.0;           ///< of the interval
  std::size_t points = 0;
  /// Not ok, yet measured: the curve has points enough but no τ^-½ term shows above the
  /// white angle noise (N² fitted ≤ 0). `upper` is then the 95 % upper bound of N.
  bool below_resolution = false;
  double upper = 0.0;
};
ArwFit fit_arw(std::span<const AllanPoint> curve, double tau_min_s, double tau_max_s);

/// An ARW whose 95 % upper bound lies more than this many times above it is not measured:
/// the record allows a walk an order of magnitude larger. (The golden sessions' bounds lie
/// within 1.7× of their estimates; under the white noise of the edges' angle on the
/// independent simulator's resonator dithers, 30 s, 60× to 1e29×.)
inline constexpr double kArwResolvedWithin = 10.0;
/// Whether an ARW N and its 95 % interval pin the walk down: the interval holds N and its
/// upper bound lies within kArwResolvedWithin of it (NaN or infinite bounds do not).
constexpr bool arw_resolved(double arw, double lo, double hi) {
  return arw > 0.0 && lo <= arw && hi >= arw && hi <= kArwResolvedWithin * arw;
}

}  // namespace rlgc
