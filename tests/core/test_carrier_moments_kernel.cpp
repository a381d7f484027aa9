// SPDX-License-Identifier: GPL-3.0-or-later
// The block sums behind the edge fit: each path the CPU has (portable, AVX2) gives the sums
// of Eigen's dot products and sums over the same columns, to the bit, for every row count a
// block can hold, and forms each row's values from its x, sin, cos and ψ as the scalar
// formulas do, to the bit — the fits, and a replay's cache of them, do not depend on the
// machine.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "rlgc/core/compensator/carrier_moments.hpp"
#include "rlgc/core/compensator/carrier_moments_kernel.hpp"

using namespace rlgc;

namespace {

constexpr int kRows = CarrierMoments::kBlockRows;
constexpr int kColumns = CarrierMoments::kColumns;
constexpr int kCount = CarrierMoments::Sums::kCount;
constexpr int kPowers = 6;  // the block's first columns: x¹ … x⁶
/// Each later column's series length (its x-powers 0 … length − 1), in the block's order.
constexpr std::array<int, kColumns - kPowers> kLengths = {7, 7, 7, 5, 5, 5, 5, 3, 2, 4, 4, 2};

using Block = Eigen::Matrix<double, kRows, kColumns, Eigen::ColMajor>;

/// The sums as Eigen's reductions take them (what CarrierMoments did before its kernel).
template <typename Rows>
std::array<double, kCount> eigen_sums(const Eigen::MatrixBase<Rows>& b) {
  std::array<double, kCount> out{};
  std::size_t o = 0;
  out[o++] = static_cast<double>(b.rows());
  for (int p = 1; p <= kPowers; ++p) out[o++] = b.col(p - 1).sum();
  for (int s = 0; s < kColumns - kPowers; ++s) {
    const auto f = b.col(kPowers + s);
    out[o++] = f.sum();
    for (int p = 1; p < kLengths[static_cast<std::size_t>(s)]; ++p) out[o++] = b.col(p - 1).dot(f);
  }
  EXPECT_EQ(o, static_cast<std::size_t>(kCount));
  return out;
}

Block random_block(std::mt19937_64& rng) {
  // Values of every sign and a wide range of magnitudes, so that the order of additions shows.
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  Block b;
  for (int c = 0; c < kColumns; ++c) {
    for (int r = 0; r < kRows; ++r) b(r, c) = std::ldexp(mantissa(rng), exponent(rng));
  }
  return b;
}

using Kernel = void (*)(const double*, int, double*);

void expect_bit_for_bit(Kernel kernel, const char* name) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 8; ++trial) {
    const Block b = random_block(rng);
    for (int rows = 1; rows <= kRows; ++rows) {
      const auto expected = rows == kRows ? eigen_sums(b) : eigen_sums(b.topRows(rows));
      std::array<double, kCount> got{};
      kernel(b.data(), rows, got.data());
      for (int i = 0; i < kCount; ++i) {
        // Bitwise: a sum differing in its last bit changes a fit, and its cache's key.
        EXPECT_EQ(std::memcmp(&got[static_cast<std::size_t>(i)], &expected[static_cast<std::size_t>(i)], sizeof(double)), 0)
            << name << ": " << rows << " rows, sum " << i << ": " << got[static_cast<std::size_t>(i)] << " against "
            << expected[static_cast<std::size_t>(i)];
      }
    }
  }
}

/// A row's values as CarrierMoments::add formed them, one row at a time, before its kernel.
std::array<double, kColumns> scalar_row(double x, double s, double c, double psi) {
  std::array<double, kColumns> r{};
  double xp = x;
  for (int p = 1; p <= kPowers; ++p) {
    r[static_cast<std::size_t>(p - 1)] = xp;
    xp *= x;
  }
  const double s_sq = s * s;
  const double cos2 = 1.0 - 2.0 * s_sq;
  const double sin2 = 2.0 * s * c;
  const double sin3 = s * (3.0 - 4.0 * s_sq);
  // cos 2, cos 4, cos 6, sin 2, sin 4, sin, sin 3, cos, ψ, ψ·sin, ψ·sin 3, ψ·cos
  const std::array<double, kColumns - kPowers> f = {cos2, 2.0 * cos2 * cos2 - 1.0, 1.0 - 2.0 * sin3 * sin3,
                                                    sin2, 2.0 * sin2 * cos2,       s,
                                                    sin3, c,                       psi,
                                                    psi * s, psi * sin3,           psi * c};
  for (std::size_t k = 0; k < f.size(); ++k) r[kPowers + k] = f[k];
  return r;
}

void expect_rows_bit_for_bit(Kernel expand, const char* name) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  for (int rows = 1; rows <= kRows; ++rows) {
    std::vector<double> base(static_cast<std::size_t>(kRows) * 4);
    for (int r = 0; r < kRows; ++r) {
      const double a = angle(rng);
      base[static_cast<std::size_t>(r)] = unit(rng);
      base[static_cast<std::size_t>(kRows + r)] = std::sin(a);
      base[static_cast<std::size_t>(2 * kRows + r)] = std::cos(a);
      base[static_cast<std::size_t>(3 * kRows + r)] = 300.0 * unit(rng);
    }
    std::vector<double> block(static_cast<std::size_t>(kRows) * kColumns, 0.0);
    expand(base.data(), rows, block.data());
    for (int r = 0; r < rows; ++r) {
      const auto at = [&](int column) { return base[static_cast<std::size_t>(column * kRows + r)]; };
      const auto expected = scalar_row(at(0), at(1), at(2), at(3));
      for (int c = 0; c < kColumns; ++c) {
        const double got = block[static_cast<std::size_t>(c * kRows + r)];
        ASSERT_EQ(std::memcmp(&got, &expected[static_cast<std::size_t>(c)], sizeof got), 0)
            << name << ": " << rows << " rows, row " << r << ", column " << c << ": " << got << " against "
            << expected[static_cast<std::size_t>(c)];
      }
    }
  }
}

}  // namespace

TEST(CarrierMomentsKernel, EachPathFormsTheRowsAsTheScalarFormulasDo) {
  expect_rows_bit_for_bit(carrier_moments_kernel::expand_portable, "portable");
  if (carrier_moments_kernel::avx2_available()) expect_rows_bit_for_bit(carrier_moments_kernel::expand_avx2, "avx2");
}

using CarrierKernel = void (*)(double*, int, double, double);

/// sin ωu, cos ωu and u/h of every row, against libm's, over a window's u (|ωu| ≤ 1.05π,
/// every quadrant and its edges) and past it.
void expect_carrier_within_an_ulp_or_two(CarrierKernel carrier, const char* name) {
  constexpr double kOmega_rad_per_s = 2.0 * M_PI * 400.0;
  constexpr double kHalf_s = 0.5 / 400.0;
  constexpr double kTolerance = 4.5e-16;  // two ulps of 1
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> reach(-1.3 * kHalf_s, 1.3 * kHalf_s);
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> base(static_cast<std::size_t>(kRows) * 4, 0.0);
    std::vector<double> u(kRows);
    for (int r = 0; r < kRows; ++r) {
      u[static_cast<std::size_t>(r)] = reach(rng);
      // Some rows on the quadrants' edges: ωu a multiple of π/4, to the double.
      if (r % 8 == 0) u[static_cast<std::size_t>(r)] = (M_PI / 4.0) * ((trial + r) % 11 - 5) / kOmega_rad_per_s;
      base[static_cast<std::size_t>(r)] = u[static_cast<std::size_t>(r)];
    }
    carrier(base.data(), kRows, kOmega_rad_per_s, 1.0 / kHalf_s);
    for (int r = 0; r < kRows; ++r) {
      const double ur = u[static_cast<std::size_t>(r)];
      const double theta = ur * kOmega_rad_per_s;
      const double ds = std::abs(base[static_cast<std::size_t>(kRows + r)] - std::sin(theta));
      const double dc = std::abs(base[static_cast<std::size_t>(2 * kRows + r)] - std::cos(theta));
      worst = std::max({worst, ds, dc});
      ASSERT_LE(ds, kTolerance) << name << ": sin at ωu = " << theta;
      ASSERT_LE(dc, kTolerance) << name << ": cos at ωu = " << theta;
      ASSERT_EQ(base[static_cast<std::size_t>(r)], ur * (1.0 / kHalf_s)) << name << ": x at u = " << ur;
    }
  }
  std::printf("%s: sin and cos within %.2g of libm's\n", name, worst);
}

TEST(CarrierMomentsKernel, EachPathFormsTheCarrierWithinAnUlpOrTwo) {
  expect_carrier_within_an_ulp_or_two(carrier_moments_kernel::carrier_portable, "portable");
  if (carrier_moments_kernel::avx2_available()) {
    expect_carrier_within_an_ulp_or_two(carrier_moments_kernel::carrier_avx2, "avx2");
  }
}

TEST(CarrierMomentsKernel, ThePortablePathGivesEigensSumsBitForBit) {
  expect_bit_for_bit(carrier_moments_kernel::sums_portable, "portable");
}

TEST(CarrierMomentsKernel, TheAvx2PathGivesEigensSumsBitForBit) {
  if (!carrier_moments_kernel::avx2_available()) GTEST_SKIP() << "this CPU has no AVX2";
  expect_bit_for_bit(carrier_moments_kernel::sums_avx2, "avx2");
}

TEST(CarrierMomentsKernel, TheDispatchedPathIsOneOfThem) {
  std::printf("this CPU: the %s path\n", carrier_moments_kernel::avx2_available() ? "AVX2" : "portable");
  expect_bit_for_bit(carrier_moments_kernel::sums, "dispatched");
}
