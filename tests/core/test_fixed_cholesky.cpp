// SPDX-License-Identifier: GPL-3.0-or-later
// FixedCholesky (L·D·Lᵀ) against Eigen's LLT on the sizes the compensator solves (the model's filters
// 2 to 12 unknowns, the joint fit's 4 to 12), and its refusals.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "rlgc/core/fixed_cholesky.hpp"

using namespace rlgc;

namespace {

/// A symmetric positive-definite matrix of condition ≈ 10^spread, only its lower triangle set
/// (the upper holds garbage: the factorisation must not read it).
template <int K>
Eigen::Matrix<double, K, K> spd(std::mt19937_64& rng, double spread) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, K, K> q;
  for (int i = 0; i < K; ++i)
    for (int j = 0; j < K; ++j) q(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::Matrix<double, K, K>> qr(q);
  const Eigen::Matrix<double, K, K> u = qr.householderQ();
  Eigen::Matrix<double, K, 1> d;
  for (int i = 0; i < K; ++i) d(i) = std::pow(10.0, spread * i / std::max(K - 1, 1));
  Eigen::Matrix<double, K, K> a = u * d.asDiagonal() * u.transpose();
  for (int i = 0; i < K; ++i)
    for (int j = i + 1; j < K; ++j) a(i, j) = 1e300;
  return a;
}

template <int K>
void matches_eigen(int cases) {
  std::mt19937_64 rng(K);
  std::normal_distribution<double> normal;
  for (int c = 0; c < cases; ++c) {
    const Eigen::Matrix<double, K, K> a = spd<K>(rng, 6.0);
    Eigen::Matrix<double, K, 1> b;
    for (int i = 0; i < K; ++i) b(i) = normal(rng);
    const Eigen::LLT<Eigen::Matrix<double, K, K>> eigen(a);
    ASSERT_EQ(eigen.info(), Eigen::Success);
    const FixedCholesky<K> mine(a);
    ASSERT_TRUE(mine.ok());
    const Eigen::Matrix<double, K, 1> want = eigen.solve(b);
    const Eigen::Matrix<double, K, 1> got = mine.solve(b);
    // Condition 1e6: both are backward stable, so they agree to ≈ 1e-16·1e6.
    EXPECT_LT((got - want).norm(), 1e-9 * want.norm()) << "K=" << K << " case " << c;
    Eigen::Matrix<double, K, 1> lower = b;
    eigen.matrixL().solveInPlace(lower);
    EXPECT_NEAR(mine.inverse_quadratic(b), lower.squaredNorm(), 1e-9 * lower.squaredNorm());
    EXPECT_NEAR(mine.smallest_pivot(), eigen.matrixLLT().diagonal().cwiseAbs2().minCoeff(),
                1e-9 * eigen.matrixLLT().diagonal().cwiseAbs2().minCoeff());
  }
}

}  // namespace

TEST(FixedCholesky, MatchesEigensLltOnEverySizeTheCompensatorSolves) {
  matches_eigen<2>(50);
  matches_eigen<4>(50);
  matches_eigen<6>(50);
  matches_eigen<10>(50);
  matches_eigen<12>(50);
}

TEST(FixedCholesky, RefusesWhatIsNotPositiveDefinite) {
  Eigen::Matrix3d a;
  a << 1.0, 0.0, 0.0,  //
      2.0, 1.0, 0.0,   // the lower triangle of [[1, 2], [2, 1]]: eigenvalues 3 and −1
      0.0, 0.0, 1.0;
  EXPECT_FALSE(FixedCholesky<3>(a).ok());
  Eigen::Matrix3d singular = Eigen::Matrix3d::Identity();
  singular(2, 2) = 0.0;
  EXPECT_FALSE(FixedCholesky<3>(singular).ok());
  Eigen::Matrix3d not_a_number = Eigen::Matrix3d::Identity();
  not_a_number(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(FixedCholesky<3>(not_a_number).ok());
  // Refactoring a good matrix afterwards works.
  FixedCholesky<3> f(not_a_number);
  EXPECT_TRUE(f.compute(Eigen::Matrix3d::Identity()));
  EXPECT_TRUE(f.ok());
}

namespace {

/// After a change confined to columns `from`… (the joint fit's offsets' prior on the last two
/// diagonal entries), refactoring only those columns gives what a full factorisation gives,
/// bit for bit: solves, the variance factor and the smallest pivot all equal.
template <int K>
void trailing_is_exact(int cases) {
  std::mt19937_64 rng(100 + K);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 10.0);
  for (int c = 0; c < cases; ++c) {
    Eigen::Matrix<double, K, K> a = spd<K>(rng, 4.0);
    for (int from = 1; from < K; ++from) {
      FixedCholesky<K> part(a);
      ASSERT_TRUE(part.ok());
      Eigen::Matrix<double, K, K> moved = a;
      for (int j = from; j < K; ++j) moved(j, j) += uniform(rng) * moved(j, j);
      if (from + 1 < K) moved(K - 1, from) *= 1.01;  // an off-diagonal entry of the trailing columns too
      ASSERT_TRUE(part.recompute_trailing(moved, from));
      const FixedCholesky<K> full(moved);
      ASSERT_TRUE(full.ok());
      Eigen::Matrix<double, K, 1> b;
      for (int i = 0; i < K; ++i) b(i) = normal(rng);
      const Eigen::Matrix<double, K, 1> x_part = part.solve(b);
      const Eigen::Matrix<double, K, 1> x_full = full.solve(b);
      for (int i = 0; i < K; ++i) EXPECT_EQ(x_part(i), x_full(i)) << "K=" << K << " from " << from;
      EXPECT_EQ(part.inverse_quadratic(b), full.inverse_quadratic(b));
      EXPECT_EQ(part.smallest_pivot(), full.smallest_pivot());
    }
  }
}

}  // namespace

TEST(FixedCholesky, RefactoringTheTrailingColumnsEqualsAFullFactorisation) {
  trailing_is_exact<4>(10);
  trailing_is_exact<10>(10);
  trailing_is_exact<12>(10);
  // A trailing change that is not positive definite is refused, and a refused factorisation
  // is not a base for another trailing one (it factors in full).
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  FixedCholesky<3> f(a);
  Eigen::Matrix3d bad = a;
  bad(2, 2) = -1.0;
  EXPECT_FALSE(f.recompute_trailing(bad, 2));
  EXPECT_FALSE(f.ok());
  EXPECT_TRUE(f.recompute_trailing(a, 2));
  EXPECT_TRUE(f.ok());
}
