// SPDX-License-Identifier: GPL-3.0-or-later
// The block sums behind the edge fit: each path the CPU has (portable, AVX2) gives the sums
// of Eigen's dot products and sums over the same columns, to the bit, for every row count a
// block can hold — the fits, and a replay's cache of them, do not depend on the machine.
#include <gtest/gtest.h>

#include <array>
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

}  // namespace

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
