// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/allan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>
#include <utility>

#include <Eigen/Dense>

#include "rlgc/core/analysis/allan_stream.hpp"

namespace rlgc {
namespace {

/// Flicker-floor constant: σ_min = 0.664·B for bias instability B.
constexpr double kFlickerFloor = 0.664;

double normal_quantile(double p) {
  // Acklam's rational approximation (|error| < 1.2e-9).
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  if (p < kLow) {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - kLow) return -normal_quantile(1.0 - p);
  const double q = p - 0.5;
  const double r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

/// Riley's EDF approximation for the overlapping ADEV of white FM noise.
double edf_white_fm(std::size_t n_phase, std::size_t m) {
  const double n = static_cast<double>(n_phase);
  const double mm = static_cast<double>(m);
  const double edf = (3.0 * (n - 1.0) / (2.0 * mm) - 2.0 * (n - 2.0) / n) * 4.0 * mm * mm /
                     (4.0 * mm * mm + 5.0);
  return std::max(edf, 1.0);
}

}  // namespace

double regularized_gamma_p(double a, double x) {
  if (!(x > 0.0)) return 0.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series: P = e^−x·x^a/Γ(a+1)·Σ x^n/((a+1)…(a+n)).
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < 1000 && std::abs(term) > 1e-16 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return std::min(1.0, sum * std::exp(log_prefix));
  }
  // Continued fraction for Q = 1 − P (modified Lentz).
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefix) * h);
}

double chi_square_quantile(double p, double dof) {
  // The χ² CDF is P(ν/2, x/2): solve it by bisection, bracketed from the Wilson–Hilferty
  // approximation (good to ~1 % for ν ≥ 3, useless below).
  const double z = normal_quantile(p);
  const double h = 2.0 / (9.0 * dof);
  const double t = 1.0 - h + z * std::sqrt(h);
  constexpr double kWilsonHilfertyExact_dof = 100.0;  // its error is below 1e-4 from here on
  if (dof >= kWilsonHilfertyExact_dof) return dof * t * t * t;
  const double guess = t > 0.0 ? dof * t * t * t : 1e-3 * dof;
  double lo = 0.0;
  double hi = std::max(guess, dof) * 2.0 + 10.0;
  while (regularized_gamma_p(0.5 * dof, 0.5 * hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-10 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (regularized_gamma_p(0.5 * dof, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::vector<std::size_t> octave_factors(std::size_t n_phase) {
  std::vector<std::size_t> f;
  for (std::size_t m = 1; m <= n_phase / 4; m *= 2) f.push_back(m);
  return f;
}

std::vector<std::size_t> decade_factors(std::size_t n_phase) {
  std::vector<std::size_t> f;
  for (std::size_t m = 1; m <= n_phase / 4; m *= 10) f.push_back(m);
  return f;
}

std::vector<std::size_t> factors_for_taus(std::span<const double> taus_s, double tau0_s,
                                          std::size_t n_phase) {
  std::vector<std::size_t> f;
  for (const double tau : taus_s) {
    const auto m = static_cast<std::size_t>(std::max(1.0, std::round(tau / tau0_s)));
    if (n_phase >= 3 && m <= (n_phase - 1) / 2) f.push_back(m);
  }
  return f;
}

std::vector<double> phase_from_frequency(std::span<const double> y, double tau0_s) {
  std::vector<double> x(y.size() + 1, 0.0);
  for (std::size_t i = 0; i < y.size(); ++i) x[i + 1] = x[i] + tau0_s * y[i];
  return x;
}

std::vector<AllanPoint> allan_deviation(std::span<const double> x, double tau0_s,
                                        std::span<const std::size_t> factors) {
  std::vector<std::size_t> usable;
  for (const std::size_t m : factors) {
    if (m > 0 && x.size() >= 2 * m + 1) usable.push_back(m);
  }
  const SpanPhaseStore store(x);
  StreamingAllan allan(store, usable);
  allan.set_jobs(std::max(1U, std::thread::hardware_concurrency()));
  allan.update();
  return allan.curve(tau0_s);
}

void set_oadev_bounds(AllanPoint& pt, std::size_t n_phase) {
  pt.edf = edf_white_fm(n_phase, pt.m);
  pt.oadev_lo = pt.oadev * std::sqrt(pt.edf / chi_square_quantile(0.975, pt.edf));
  pt.oadev_hi = pt.oadev * std::sqrt(pt.edf / chi_square_quantile(0.025, pt.edf));
}

namespace {

/// A point's weight in a least-squares fit of AVAR: its relative error is ≈ √(2/edf), so
/// edf/(2·AVAR²), with AVAR the previous pass's model where it predicts one (> 0), else the
/// point's own.
double avar_weight(const AllanPoint& p, double predicted_avar) {
  const double avar = predicted_avar > 0.0 ? predicted_avar : p.oadev * p.oadev;
  return p.edf / (2.0 * avar * avar);
}

/// The normal equations with the terms not in `use` taken out: their rows and columns the
/// identity's (and their right side 0), so that the solve and the inverse hold for the rest.
void keep_terms(Eigen::Matrix3d& a, Eigen::Vector3d& b, const std::array<bool, 3>& use) {
  for (int k = 0; k < 3; ++k) {
    if (!use[static_cast<std::size_t>(k)]) {
      a.row(k).setZero();
      a.col(k).setZero();
      a(k, k) = 1.0;
      b(k) = 0.0;
    }
  }
}

/// The 95 % interval of N = √(N²) from σ(N²), never narrower than the best single point's χ²
/// spread at `edf_best`: σ(N) = max(σ(N²)/(2N), N/√(2·edf_best)), its EDF ½(N/σ(N))².
struct ArwInterval {
  double standard_error = 0.0;
  double edf = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};
ArwInterval arw_interval(double arw, double var_n2, double edf_best) {
  ArwInterval r;
  const double se_fit = std::sqrt(std::max(var_n2, 0.0)) / (2.0 * arw);
  const double se_point = edf_best > 0.0 ? arw / std::sqrt(2.0 * edf_best) : 0.0;
  r.standard_error = std::max(se_fit, se_point);
  if (!(r.standard_error > 0.0)) return r;
  r.edf = 0.5 * (arw / r.standard_error) * (arw / r.standard_error);
  r.lo = arw * std::sqrt(r.edf / chi_square_quantile(0.975, r.edf));
  r.hi = arw * std::sqrt(r.edf / chi_square_quantile(0.025, r.edf));
  if (!(std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo <= arw && arw <= r.hi)) {
    // So few degrees of freedom (≲ 0.02) that the χ² quantiles underflow: the walk is bounded
    // by nothing the record holds (they had given lo = hi = 7.9e25 for an N of 0.008).
    r.lo = 0.0;
    r.hi = std::numeric_limits<double>::infinity();
  }
  return r;
}

using Terms = std::array<bool, 3>;  // which of 3Q², N², B²·(2 ln 2/π) a fit may use
constexpr Terms kAllTerms{true, true, true};

/// Weighted linear least squares of AVAR(τ) on [τ⁻², τ⁻¹, 1] over the points, weighted by
/// `model` (the previous pass's fit) when given, else by the points' own AVAR. Only the terms
/// `allowed`; those that fit negative are dropped and the rest refitted. Returns the three
/// coefficients (0 for a term not used), and their variances into `variances` when given (the
/// diagonal of (AᵀWA)⁻¹ over the terms kept: theirs were the points independent).
Eigen::Vector3d fit_avar_terms(std::span<const AllanPoint> curve, const Eigen::Vector3d* model = nullptr,
                               Eigen::Vector3d* variances = nullptr, const Terms& allowed = kAllTerms) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d aty = Eigen::Vector3d::Zero();
  for (const AllanPoint& p : curve) {
    const double avar = p.oadev * p.oadev;
    if (!(avar > 0.0)) continue;
    const Eigen::Vector3d row(1.0 / (p.tau_s * p.tau_s), 1.0 / p.tau_s, 1.0);
    const double w = avar_weight(p, model != nullptr ? row.dot(*model) : 0.0);
    ata += w * row * row.transpose();
    aty += w * row * avar;
  }
  Terms use = allowed;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int attempt = 0; attempt < 3; ++attempt) {
    Eigen::Matrix3d a = ata;
    Eigen::Vector3d b = aty;
    keep_terms(a, b, use);
    c = a.ldlt().solve(b);
    bool all_ok = true;
    for (int k = 0; k < 3; ++k) {
      if (c(k) < 0.0) {
        use[static_cast<std::size_t>(k)] = false;
        all_ok = false;
      }
    }
    if (all_ok) break;
  }
  if (variances != nullptr) {
    Eigen::Matrix3d a = ata;
    Eigen::Vector3d b = aty;
    keep_terms(a, b, use);
    const Eigen::Matrix3d inverse = a.inverse();
    for (int k = 0; k < 3; ++k) (*variances)(k) = use[static_cast<std::size_t>(k)] ? inverse(k, k) : 0.0;
  }
  return c;
}

/// A fitted flicker term B² counts as resolved when it exceeds this many of its standard
/// errors (the points taken as independent); otherwise the fit is repeated without it.
constexpr double kFlickerResolved = 2.0;

/// A fit's χ² beyond this many times its degrees of freedom: the terms do not describe the
/// curve. Over the angle-source study's 48 sessions (24 random virtual gyros, 80 s, both
/// angles; compensated): every edges' curve 0.1–3.2 (N 0.92–1.13 of the truth); the
/// pick-off's 0.9–5.0 on 4 gyros (N 0.90–1.18), 6–131 on the other 20, where N read 0–45×
/// the truth.
constexpr double kMisfitPerDof = 5.0;

/// Weights from the points' own AVAR favour the points that scattered low (a point 30 % low
/// weighs twice what it should), and the longest τ, whose scatter is largest, weigh most: the
/// fit is therefore repeated with the weights of the model it found (iteratively reweighted
/// least squares) until the terms settle.
constexpr int kMaxReweightings = 10;
constexpr double kReweightTolerance = 1e-9;

/// Iteratively reweighted least squares: from the first pass `c`, `fit(&model)` is repeated
/// with the weights of the model it found until the terms settle (or stop being finite).
template <typename Terms, typename Fit>
Terms reweighted(Terms c, const Fit& fit) {
  for (int i = 0; i < kMaxReweightings && c.allFinite(); ++i) {
    const Terms model = c;
    c = fit(&model);
    if ((c - model).norm() <= kReweightTolerance * model.norm()) break;
  }
  return c;
}

/// The dither-free angle has a sample per half cycle, and the two halves' samples can differ by
/// a fixed error (a pick-off comparator's offset puts its rising and falling crossings at
/// different dither phases): an alternation that cancels in every difference over an even
/// number of samples and inflates the odd ones, which no noise term describes. The fit uses
/// the even averaging factors when the curve has enough of them.
constexpr std::size_t kMinFitPoints = 3;

std::vector<AllanPoint> points_for_fit(std::span<const AllanPoint> curve) {
  std::vector<AllanPoint> even;
  for (const AllanPoint& p : curve) {
    if (p.m % 2 == 0) even.push_back(p);
  }
  if (even.size() < kMinFitPoints) return {curve.begin(), curve.end()};
  return even;
}

/// The fit's degrees of freedom: its points less the terms it kept.
double fit_dof(std::span<const AllanPoint> points, const Eigen::Vector3d& c) {
  int terms = 0;
  for (int k = 0; k < 3; ++k) terms += c(k) > 0.0 ? 1 : 0;
  return static_cast<double>(points.size()) - terms;
}

/// How closely the terms are asked to follow the curve's shape, beyond its points' scatter:
/// 5 % of AVAR (2.5 % of ADEV). A white angle noise that is slightly coloured at short τ,
/// where the points' EDF run to 10⁴, must not fail a curve whose N it hardly moves: the
/// independent simulator's 15 cm gyro, through its pick-off, departs by 5–9 % at 2–16 τ₀ (χ²
/// 108 on 10 degrees of freedom at the EDF alone) and reads N 1.09 of the truth.
constexpr double kShapeTolerance = 0.05;

/// Σ (AVAR − model)²/var over the points, var = model²·(2/EDF + kShapeTolerance²): χ² with
/// (points − terms) degrees of freedom were the points independent, their scatter that of
/// white FM, and the terms right to within kShapeTolerance.
double fit_chi_square(std::span<const AllanPoint> curve, const Eigen::Vector3d& c) {
  double chi2 = 0.0;
  for (const AllanPoint& p : curve) {
    const double avar = p.oadev * p.oadev;
    if (!(avar > 0.0)) continue;
    const Eigen::Vector3d row(1.0 / (p.tau_s * p.tau_s), 1.0 / p.tau_s, 1.0);
    const double model = row.dot(c);
    if (!(model > 0.0)) return std::numeric_limits<double>::infinity();
    const double variance = model * model * (2.0 / p.edf + kShapeTolerance * kShapeTolerance);
    chi2 += (avar - model) * (avar - model) / variance;
  }
  return chi2;
}

}  // namespace

std::string NoiseTerms::misfit_reason() const {
  constexpr const char* kFormat =
      "the Allan curve is not white angle noise, a walk and a flicker floor: their fit leaves χ² %.0f on %.0f "
      "degrees of freedom";
  std::string text(static_cast<std::size_t>(std::snprintf(nullptr, 0, kFormat, misfit_chi2, misfit_dof)), '\0');
  std::snprintf(text.data(), text.size() + 1, kFormat, misfit_chi2, misfit_dof);
  return text;
}

NoiseTerms fit_noise_terms(std::span<const AllanPoint> curve) {
  NoiseTerms t;
  if (curve.size() < 3) return t;
  double min_dev = curve.front().oadev;
  for (const AllanPoint& p : curve) min_dev = std::min(min_dev, p.oadev);
  const std::vector<AllanPoint> points = points_for_fit(curve);
  const auto fit_with = [&](const Terms& terms, Eigen::Vector3d& variances) {
    const Eigen::Vector3d c = reweighted(fit_avar_terms(points, nullptr, nullptr, terms),
                                         [&](const Eigen::Vector3d* model) {
                                           return fit_avar_terms(points, model, nullptr, terms);
                                         });
    variances.setZero();
    // The variances at the weights the terms settled on.
    if (c.allFinite()) (void)fit_avar_terms(points, &c, &variances, terms);
    return c;
  };
  Eigen::Vector3d variances;
  Eigen::Vector3d c = fit_with(kAllTerms, variances);
  // A flicker floor the curve does not resolve is left out: fitted, B² ≥ 0 takes up the long
  // τ's upward scatter and leaves their downward scatter to N², so N reads low wherever the
  // τ^-½ part shows only in the last octaves (synthetic white angle noise and walk, no
  // flicker, the walk hidden to τ = 1 s of 20 s: N 0.965 of the truth on average over 40
  // sessions with B, 0.994 without; hidden to 3 s, 0.945 and 0.992).
  if (c(2) > 0.0 && !(c(2) > kFlickerResolved * std::sqrt(variances(2)))) c = fit_with({true, true, false}, variances);
  // A curve the terms do not describe gives no walk to read: the points' high EDF at short τ
  // let a hump there (errors correlated over a few samples, a dither's fit that misses its
  // motion in one window and the next) set the fit and be read as a walk (a dither drawn once
  // a cycle: N 58× the truth with a 95 % interval of ±20 %; χ² 95 on 9 degrees of freedom,
  // 447 at the points' scatter alone).
  // Letting the missed points go instead found a stretch of τ that a pick-off's patterned
  // rounding fits as a walk 3× its truth, ±5 %, where the whole curve had shown none.
  const double dof = fit_dof(points, c);
  t.misfit_chi2 = fit_chi_square(points, c);
  t.misfit_dof = dof;
  t.described = !(dof > 0.0) || t.misfit_chi2 <= kMisfitPerDof * dof;
  t.quantization = std::sqrt(std::max(c(0), 0.0) / 3.0);
  t.arw = t.described ? std::sqrt(std::max(c(1), 0.0)) : 0.0;
  if (t.arw > 0.0 && c.allFinite()) {
    double edf_best = 0.0;
    for (const AllanPoint& p : points) edf_best = std::max(edf_best, p.edf);
    const ArwInterval interval = arw_interval(t.arw, variances(1), edf_best);
    t.arw_lo = interval.lo;
    t.arw_hi = interval.hi;
    t.arw_edf = interval.edf;
  }
  t.bias_instability = min_dev / kFlickerFloor;
  // σ at τ = 1 s by log-log interpolation of the curve.
  for (std::size_t i = 1; i < curve.size(); ++i) {
    if (curve[i - 1].tau_s <= 1.0 && curve[i].tau_s >= 1.0) {
      const double f = std::log(1.0 / curve[i - 1].tau_s) / std::log(curve[i].tau_s / curve[i - 1].tau_s);
      t.sigma_at_1s = std::exp(std::log(curve[i - 1].oadev) +
                               f * (std::log(curve[i].oadev) - std::log(curve[i - 1].oadev)));
      break;
    }
  }
  t.ok = t.arw > 0.0;
  return t;
}

ArwFit fit_arw(std::span<const AllanPoint> curve, double tau_min_s, double tau_max_s) {
  ArwFit f;
  Eigen::Matrix2d ata;
  Eigen::Vector2d aty;
  double edf_best = 0.0;
  // Weighted as in fit_noise_terms: by the previous pass's model (reweighted below).
  auto accumulate = [&](const Eigen::Vector2d* model) {
    ata.setZero();
    aty.setZero();
    edf_best = 0.0;
    f.points = 0;
    for (const AllanPoint& p : curve) {
      const double avar = p.oadev * p.oadev;
      if (p.tau_s < tau_min_s || p.tau_s > tau_max_s || !(avar > 0.0)) continue;
      const Eigen::Vector2d row(1.0 / (p.tau_s * p.tau_s), 1.0 / p.tau_s);
      const double w = avar_weight(p, model != nullptr ? row.dot(*model) : 0.0);
      ata += w * row * row.transpose();
      aty += w * row * avar;
      edf_best = std::max(edf_best, p.edf);
      ++f.points;
    }
  };
  double var_n2 = 0.0;
  auto solve = [&] {
    Eigen::Vector2d c = ata.ldlt().solve(aty);
    if (c(0) < 0.0) {  // no white angle noise to speak of: the −½ line alone
      c = Eigen::Vector2d(0.0, aty(1) / ata(1, 1));
      var_n2 = 1.0 / ata(1, 1);
    } else {
      var_n2 = ata.inverse()(1, 1);
    }
    return c;
  };
  accumulate(nullptr);
  if (f.points < 2) return f;
  const Eigen::Vector2d c = reweighted(solve(), [&](const Eigen::Vector2d* model) {
    accumulate(model);
    return solve();
  });
  if (!std::isfinite(c(1))) return f;
  if (!(c(1) > 0.0)) {
    // N² is consistent with nothing: the random walk is below what this curve resolves.
    // Its one-sided 95 % bound (N² ≤ fitted + 1.645 σ), never below one σ of N².
    constexpr double kOneSided95 = 1.645;
    const double sigma_n2 = std::sqrt(std::max(var_n2, 0.0));
    f.below_resolution = sigma_n2 > 0.0;
    f.upper = std::sqrt(std::max(c(1) + kOneSided95 * sigma_n2, sigma_n2));
    return f;
  }
  f.arw = std::sqrt(c(1));
  f.quantization = std::sqrt(c(0) / 3.0);
  // σ(N) from σ(N²) = 2N·σ(N); never below the best single point's χ² spread.
  const ArwInterval interval = arw_interval(f.arw, var_n2, edf_best);
  f.standard_error = interval.standard_error;
  f.edf = interval.edf;
  f.lo = interval.lo;
  f.hi = interval.hi;
  f.ok = true;
  return f;
}

}  // namespace rlgc
