// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The sums of one block of CarrierMoments' rows: the edge fit's costliest loop. Every path
// gives the same sums to the bit (the order of every addition is fixed, carrier_moments.cpp);
// the AVX2 one takes four rows an instruction where the portable one takes two. Declared
// here for the tests and the benchmark, which run each path the CPU has.
namespace rlgc::carrier_moments_kernel {

/// Every series' sum (CarrierMoments::Sums' layout, into out[0 … Sums::kCount)) over the first
/// `rows` (0 < rows ≤ kBlockRows) rows of a column-major block of kColumns columns of
/// kBlockRows.
void sums(const double* block, int rows, double* out);
/// The same on SSE2 (any x86-64) or plain scalar code.
void sums_portable(const double* block, int rows, double* out);
/// The same in AVX2 registers; call only where avx2_available() (elsewhere it is the portable one).
void sums_avx2(const double* block, int rows, double* out);
/// The block's values (its kColumns columns of kBlockRows) of its first `rows` rows from their
/// inputs: a column-major block of four columns, x, sin ωu, cos ωu and ψ (CarrierMoments::add).
/// Rows up to the next multiple of four (and two) may be written too.
void expand_portable(const double* base, int rows, double* block);
void expand_avx2(const double* base, int rows, double* block);
/// A block whose rows carry their time u from the window's centre (column 0) instead of x,
/// sin ωu and cos ωu: carrier() forms those three in place, x = u/h.
struct CarrierPhase {
  double omega_rad_per_s;
  double inv_half;  // 1/h
};
void carrier_portable(double* base, int rows, double omega_rad_per_s, double inv_half);
void carrier_avx2(double* base, int rows, double omega_rad_per_s, double inv_half);
/// carrier (when phase is given), expand, then sums, on the CPU's path.
void moments(double* base, int rows, const CarrierPhase* phase, double* block, double* out);
/// The same on the portable path.
void moments_portable(double* base, int rows, const CarrierPhase* phase, double* block, double* out);
/// Whether this CPU (and build) has the AVX2 path; sums() and moments() take it if so.
bool avx2_available();

}  // namespace rlgc::carrier_moments_kernel
