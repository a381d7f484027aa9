// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The Cholesky factorisation A = L·D·Lᵀ (L unit lower triangular, D diagonal) of a small
// symmetric positive-definite matrix of fixed size, and the solves with it, written with
// compile-time loop bounds and unrolled whole (`#pragma GCC unroll`: by itself GCC left the
// triangles' nested loops rolled, their counters' arithmetic in the way — 1 290 → 1 070 ns a
// joint fit, 600 → 490 ns a turnaround of the model's bank). Eigen's LLT takes fixed sizes through
// its unblocked path with run-time bounds (a matrix-vector product per column): in the model's
// filter bank it and its triangular solves were ≈ 35 % of the time (perf, bench_compensator's
// BM_LockinBank), for systems of 2 to 12 unknowns solved up to a few times per turnaround.
// The L·D·Lᵀ form needs no square root, so each column's serial chain is one division (the
// factorisations are latency-bound at these sizes). No pivoting, as LLT; reads only the lower
// triangle of A.
#include <algorithm>

#include <Eigen/Core>

// Sanitizer builds keep the loops rolled: unrolled and instrumented, the FixedCholesky test
// took three times as long to compile (≈ 6 against 2 minutes); the results are the same
// either way (the same operations in the same order).
#if defined(__SANITIZE_ADDRESS__)
#define RLGC_FIXED_CHOLESKY_UNROLL
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RLGC_FIXED_CHOLESKY_UNROLL
#endif
#endif
#ifndef RLGC_FIXED_CHOLESKY_UNROLL
#define RLGC_FIXED_CHOLESKY_UNROLL _Pragma("GCC unroll 16")
#endif

namespace rlgc {

template <int K>
class FixedCholesky {
 public:
  using Matrix = Eigen::Matrix<double, K, K>;
  using Vector = Eigen::Matrix<double, K, 1>;

  FixedCholesky() : l_(Matrix::Zero()) {}
  // L starts as a copy of `a`, not zeroed first: the fits construct one per window, and the
  // zeroing of a 10×10 alone was ≈ 3 % of a calibration (perf).
  explicit FixedCholesky(const Matrix& a) : l_(a) { factor_from(0); }
  /// Factors a + diag(add_to_diagonal) without a copy of the sum first (a ridge: the model's
  /// bank regularises every filter it solves, and the two 12×12 copies were ≈ 7 % of it).
  FixedCholesky(const Matrix& a, const Vector& add_to_diagonal) : l_(a) {
    l_.diagonal() += add_to_diagonal;
    factor_from(0);
  }

  /// Factors `a`; false (and ok() false) where a pivot is not positive (or not a number).
  bool compute(const Matrix& a) {
    l_ = a;
    return factor_from(0);
  }

  /// Factors `a` after a successful compute() of a matrix that differs from it only in
  /// columns `from` … K − 1 (their lower part): the leading columns of L and D depend on
  /// nothing there, so they are kept and only the trailing ones are recomputed — bit for bit
  /// what compute(a) gives. (The joint fit adds its offsets' prior, the last two diagonal
  /// entries, after a first solve.)
  bool recompute_trailing(const Matrix& a, int from) {
    if (!ok_ || from <= 0) return compute(a);
    for (int j = from; j < K; ++j) {
      for (int i = j; i < K; ++i) l_(i, j) = a(i, j);
    }
    return factor_from(from);
  }

  [[nodiscard]] bool ok() const { return ok_; }
  /// The smallest pivot D(j, j), the square of LLT's smallest diagonal (how near singular A
  /// is, against its diagonal).
  [[nodiscard]] double smallest_pivot() const { return d_.minCoeff(); }

  /// A⁻¹·b.
  [[nodiscard]] Vector solve(const Vector& b) const {
    Vector x = unit_lower_solve(b);
    x = x.cwiseProduct(inv_d_);
    RLGC_FIXED_CHOLESKY_UNROLL
    for (int i = K - 1; i >= 0; --i) {
      double v = x(i);
      RLGC_FIXED_CHOLESKY_UNROLL
      for (int k = i + 1; k < K; ++k) v -= l_(k, i) * x(k);
      x(i) = v;
    }
    return x;
  }

  /// eᵀ·A⁻¹·e (a fit's variance factor for the unknown e picks out).
  [[nodiscard]] double inverse_quadratic(const Vector& e) const {
    const Vector y = unit_lower_solve(e);
    return y.cwiseAbs2().dot(inv_d_);
  }

 private:
  /// Left-looking: column j needs only the finished columns before it.
  bool factor_from(int from) {
    ok_ = false;
    Vector row_d = Vector::Zero();  // row j of L times D, for the pivot and column j below it
    RLGC_FIXED_CHOLESKY_UNROLL
    for (int j = from; j < K; ++j) {
      double pivot = l_(j, j);
      RLGC_FIXED_CHOLESKY_UNROLL
      for (int k = 0; k < j; ++k) {
        row_d(k) = l_(j, k) * d_(k);
        pivot -= row_d(k) * l_(j, k);
      }
      if (!(pivot > 0.0)) return false;
      d_(j) = pivot;
      const double inv = 1.0 / pivot;
      inv_d_(j) = inv;
      RLGC_FIXED_CHOLESKY_UNROLL
      for (int i = j + 1; i < K; ++i) {
        double v = l_(i, j);
        RLGC_FIXED_CHOLESKY_UNROLL
        for (int k = 0; k < j; ++k) v -= l_(i, k) * row_d(k);
        l_(i, j) = v * inv;
      }
    }
    ok_ = true;
    return true;
  }

  /// L⁻¹·b, L with its unit diagonal. By columns: once y(k) is final it is taken from every
  /// y below it, down a contiguous column of L (SIMD pairs; by rows the same products ran
  /// down strided rows, scalar). Each y(i) still takes its terms in the order k = 0, 1, …,
  /// so the result is bit for bit the row-wise one.
  [[nodiscard]] Vector unit_lower_solve(const Vector& b) const {
    Vector y = b;
    RLGC_FIXED_CHOLESKY_UNROLL
    for (int k = 0; k + 1 < K; ++k) {
      const double yk = y(k);
      RLGC_FIXED_CHOLESKY_UNROLL
      for (int i = k + 1; i < K; ++i) y(i) -= l_(i, k) * yk;
    }
    return y;
  }

  Matrix l_;  // L below the diagonal (its unit diagonal implied)
  Vector d_ = Vector::Ones();
  Vector inv_d_ = Vector::Ones();  // 1/D: the solves multiply (a division's latency is a chain's)
  bool ok_ = false;
};

}  // namespace rlgc

#undef RLGC_FIXED_CHOLESKY_UNROLL
