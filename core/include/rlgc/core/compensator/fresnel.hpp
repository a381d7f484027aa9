// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The Fresnel integral F(x) = ∫₀ˣ exp(iπt²/2) dt = C(x) + i·S(x): the lock-in's first-order
// phase response to a turnaround, exact near the vertex where the asymptotic ripple
// (cos ψ/ψ̇ + sin ψ·ψ̈/ψ̇³) that the joint fit otherwise uses is several per cent wrong
// (estimator.cpp, docs/compensator.md).
#include <complex>

namespace rlgc {

/// Where the table ends and the asymptotic series takes over.
inline constexpr double kFresnelTableMax = 8.0;

struct FresnelValue {
  std::complex<double> integral;  ///< F(x)
  std::complex<double> phasor;    ///< exp(iπx²/2), the integrand at x
};

/// F(x) and the integrand at x, for any real x (F is odd, the integrand even), to ≈ 2e-15
/// absolute. Inside the table no libm call: the joint fit evaluates it at every crossing of
/// every window.
FresnelValue fresnel_value(double x);

inline std::complex<double> fresnel(double x) { return fresnel_value(x).integral; }

/// Beyond the Fresnel zone F(x) = (1+i)/2 − (g + i·f)·exp(iπx²/2) for x > 0, with the
/// auxiliary functions f ~ 1/(πx), g ~ 1/(π²x³): what the integral adds to those two leading
/// terms, Δf = f − 1/(πx) and Δg = g − 1/(π²x³), is smooth and does not oscillate, so it is
/// interpolated from a table. The joint fit's correction to its asymptotic ripple terms is
/// that remainder times the phasor.
struct FresnelTail {
  double dg;                    ///< Δg(|x|)
  double df;                    ///< Δf(|x|)
  std::complex<double> phasor;  ///< exp(iπx²/2)
};

/// Where the tail is tabulated: kFresnelTailMin ≤ |x| < kFresnelTableMax.
inline constexpr double kFresnelTailMin = 1.0;

/// Δg, Δf within 2e-10 of the integral's (cubic through a table 1/256 apart) and the phasor to rounding, for
/// kFresnelTailMin ≤ |x| < kFresnelTableMax; no libm call.
FresnelTail fresnel_tail(double x);

}  // namespace rlgc
