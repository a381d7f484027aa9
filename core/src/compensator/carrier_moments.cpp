// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/carrier_moments.hpp"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstring>

#include "rlgc/core/compensator/carrier_moments_kernel.hpp"

// The AVX2 path needs the GNU target attribute and the CPU check (GCC, Clang on x86-64).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RLGC_CARRIER_MOMENTS_AVX2 1
#else
#define RLGC_CARRIER_MOMENTS_AVX2 0
#endif

namespace rlgc {
namespace {

/// The series kept: Σ x^p·F for p below each one's length, F one of the carriers' products
/// (or a carrier times ψ). kOne holds Σ x^p itself, its p = 0 the row count.
enum Series : int { kOne, kCos2, kCos4, kCos6, kSin2, kSin4, kSin1, kSin3, kCos1, kPsi, kPsiSin1, kPsiSin3, kPsiCos1, kSeries };

// Lengths from the carriers' maximum powers: a product f·g reaches x^(P_f + P_g).
constexpr int kP1 = CarrierMoments::kMaxOnePower;
constexpr int kPs = CarrierMoments::kMaxSinPower;
constexpr int kPc = CarrierMoments::kMaxCosPower;
constexpr int kP3 = CarrierMoments::kMaxSin3Power;
constexpr int max3(int a, int b, int c) { return a > b ? (a > c ? a : c) : (b > c ? b : c); }
constexpr std::array<int, kSeries> kLength = {
    max3(2 * kP1, 2 * kPs, max3(2 * kPc, 2 * kP3, 0)) + 1,  // 1: from 1·1, sin², cos², sin 3²
    max3(2 * kPs, 2 * kPc, kPs + kP3) + 1,                   // cos 2: sin², cos², sin·sin 3
    kPs + kP3 + 1,                                           // cos 4: sin·sin 3
    2 * kP3 + 1,                                             // cos 6: sin 3²
    max3(kPs + kPc, kPc + kP3, 0) + 1,                       // sin 2: sin·cos, cos·sin 3
    kPc + kP3 + 1,                                           // sin 4: cos·sin 3
    kP1 + kPs + 1,                                           // sin: 1·sin
    kP1 + kP3 + 1,                                           // sin 3: 1·sin 3
    kP1 + kPc + 1,                                           // cos: 1·cos
    kP1 + 1,                                                 // ψ
    kPs + 1,                                                 // ψ·sin
    kP3 + 1,                                                 // ψ·sin 3
    kPc + 1,                                                 // ψ·cos
};
constexpr std::array<int, kSeries> offsets() {
  std::array<int, kSeries> o{};
  int at = 0;
  for (int s = 0; s < kSeries; ++s) {
    o[static_cast<std::size_t>(s)] = at;
    at += kLength[static_cast<std::size_t>(s)];
  }
  return o;
}
constexpr std::array<int, kSeries> kOffset = offsets();
static_assert(kOffset[kSeries - 1] + kLength[kSeries - 1] == CarrierMoments::Sums::kCount,
              "Sums::kCount is the series' total length");

// The block's columns: x¹ … x⁶, then one column per series other than kOne.
constexpr int kMaxPower = kLength[kOne] - 1;
constexpr int functionColumn(int series) { return kMaxPower + series - 1; }
static_assert(functionColumn(kSeries - 1) + 1 == 18, "the block's column count");

double at(const CarrierMoments::Sums& s, Series series, int p) {
  assert(p >= 0 && p < kLength[static_cast<std::size_t>(series)]);
  return s.v[static_cast<std::size_t>(kOffset[static_cast<std::size_t>(series)] + p)];
}

// The block's sums. Each is Σ over the block's rows of x^p·F (or of F, or of x^p), taken in
// the order Eigen's reductions took it, so that the sums, and every fit, are the same to the
// bit on either path, whatever CPU a build runs on. A dot product, and a sum over a partial block: four
// partial sums of the rows ≡ 0, 1, 2, 3 (mod 4), paired as (0 + 2) and (1 + 3), a trailing
// pair of rows added to those pairs, the pairs added, a last odd row added to that. A plain
// sum over a full block (Eigen unrolled it): the rows' pairs added as a balanced tree, then
// the pair's two halves. Each product is rounded, then added (no fused multiply-add; the
// file is built with -ffp-contract=off). The four partial sums are one vector of four lanes:
// two SSE2 registers on any x86-64, one AVX2 register where the CPU has it, which halves the
// instructions of the fit's costliest loop.
using Lanes = double __attribute__((vector_size(4 * sizeof(double))));
using Pair = double __attribute__((vector_size(2 * sizeof(double))));
using LaneBits = long long __attribute__((vector_size(4 * sizeof(long long))));
using PairBits = long long __attribute__((vector_size(2 * sizeof(long long))));
constexpr int kLanes = 4;
constexpr int kBlockPairs = CarrierMoments::kBlockRows / 2;

const double* column(const double* block, int c) { return block + static_cast<std::ptrdiff_t>(c) * CarrierMoments::kBlockRows; }

/// The four partial sums of a dot product or sum (the rows ≡ 0, 1, 2, 3 mod 4 of the whole
/// quads) finished in Eigen's order with the rows after them; term(r) is row r's value.
template <typename Term>
[[gnu::always_inline]] inline double finish(double l0, double l1, double l2, double l3, int tail, int rows, Term&& term) {
  double pair0 = l0 + l2;
  double pair1 = l1 + l3;
  int r = tail;
  if (rows - r >= 2) {
    pair0 += term(r);
    pair1 += term(r + 1);
    r += 2;
  }
  double sum = pair0 + pair1;
  if (r < rows) sum += term(r);
  return sum;
}

/// Σ of the pairs [kStart, kStart + kLength) of rows as a balanced tree, unrolled (depth
/// first: a few registers live).
template <int kStart, int kLength>
[[gnu::always_inline]] inline Pair pair_tree(const double* col) {
  if constexpr (kLength == 1) {
    Pair v;
    std::memcpy(&v, col + 2 * kStart, sizeof v);
    return v;
  } else {
    return pair_tree<kStart, kLength / 2>(col) + pair_tree<kStart + kLength / 2, kLength - kLength / 2>(col);
  }
}

/// Σ of a column's first `rows` rows.
[[gnu::always_inline]] inline double plain_sum(const double* col, int rows) {
  if (rows == CarrierMoments::kBlockRows) {
    const Pair t = pair_tree<0, kBlockPairs>(col);
    return t[0] + t[1];
  }
  Pair lo = {};
  Pair hi = {};
  const int quads = rows / kLanes;
  for (int q = 0; q < quads; ++q) {
    Pair v0;
    Pair v1;
    std::memcpy(&v0, col + kLanes * q, sizeof v0);
    std::memcpy(&v1, col + kLanes * q + 2, sizeof v1);
    lo += v0;
    hi += v1;
  }
  return finish(lo[0], lo[1], hi[0], hi[1], kLanes * quads, rows, [&](int r) { return col[r]; });
}

/// The dot products Σ x^(kFirst + i)·F, i < kCount, into out[i]. Each accumulator is a
/// register while the rows stream past: one AVX2 register of four lanes (kWide), or two SSE2
/// registers of two (generic four-lane vectors without AVX spill).
template <int kFirst, int kCount, bool kWide>
[[gnu::always_inline]] inline void dot_tile(const double* block, const double* f, int rows, double* out) {
  static_assert(kFirst >= 1, "Σ x⁰·F is F's plain sum");
  const int quads = rows / kLanes;
  std::array<std::array<double, kLanes>, kCount> lanes{};
  if constexpr (kWide) {
    Lanes acc[kCount] = {};
    for (int q = 0; q < quads; ++q) {
      Lanes fv;
      std::memcpy(&fv, f + kLanes * q, sizeof fv);
#pragma GCC unroll 8
      for (int i = 0; i < kCount; ++i) {
        Lanes xv;
        std::memcpy(&xv, column(block, kFirst + i - 1) + kLanes * q, sizeof xv);
        acc[i] += xv * fv;
      }
    }
#pragma GCC unroll 8
    for (int i = 0; i < kCount; ++i) lanes[static_cast<std::size_t>(i)] = {acc[i][0], acc[i][1], acc[i][2], acc[i][3]};
  } else {
    Pair lo[kCount] = {};  // rows ≡ 0, 1 (mod 4)
    Pair hi[kCount] = {};  // rows ≡ 2, 3
    for (int q = 0; q < quads; ++q) {
      Pair f0;
      Pair f1;
      std::memcpy(&f0, f + kLanes * q, sizeof f0);
      std::memcpy(&f1, f + kLanes * q + 2, sizeof f1);
#pragma GCC unroll 8
      for (int i = 0; i < kCount; ++i) {
        const double* x = column(block, kFirst + i - 1) + kLanes * q;
        Pair x0;
        Pair x1;
        std::memcpy(&x0, x, sizeof x0);
        std::memcpy(&x1, x + 2, sizeof x1);
        lo[i] += x0 * f0;
        hi[i] += x1 * f1;
      }
    }
#pragma GCC unroll 8
    for (int i = 0; i < kCount; ++i) lanes[static_cast<std::size_t>(i)] = {lo[i][0], lo[i][1], hi[i][0], hi[i][1]};
  }
#pragma GCC unroll 8
  for (int i = 0; i < kCount; ++i) {
    const double* x = column(block, kFirst + i - 1);
    const auto& l = lanes[static_cast<std::size_t>(i)];
    out[i] = finish(l[0], l[1], l[2], l[3], kLanes * quads, rows, [&](int r) { return x[r] * f[r]; });
  }
}

/// Σ x^p·F for p in [kFirst, kEnd), kChunk accumulators at a time (as many as the registers hold).
template <int kChunk, bool kWide, int kFirst, int kEnd>
[[gnu::always_inline]] inline void chunked_dots(const double* block, const double* f, int rows, double* out) {
  if constexpr (kFirst < kEnd) {
    constexpr int kCount = kChunk < kEnd - kFirst ? kChunk : kEnd - kFirst;
    dot_tile<kFirst, kCount, kWide>(block, f, rows, out + kFirst);
    chunked_dots<kChunk, kWide, kFirst + kCount, kEnd>(block, f, rows, out);
  }
}

template <int kChunk, bool kWide, int kS>
[[gnu::always_inline]] inline void function_sums(const double* block, int rows, double* out) {
  if constexpr (kS < kSeries) {
    constexpr auto s = static_cast<std::size_t>(kS);
    const double* f = column(block, functionColumn(kS));
    out[kOffset[s]] = plain_sum(f, rows);
    chunked_dots<kChunk, kWide, 1, kLength[s]>(block, f, rows, out + kOffset[s]);
    function_sums<kChunk, kWide, kS + 1>(block, rows, out);
  }
}

template <int kChunk, bool kWide>
[[gnu::always_inline]] inline void all_sums(const double* block, int rows, double* out) {
  out[kOffset[kOne]] = static_cast<double>(rows);
  for (int p = 1; p < kLength[kOne]; ++p) out[kOffset[kOne] + p] = plain_sum(column(block, p - 1), rows);
  function_sums<kChunk, kWide, kOne + 1>(block, rows, out);
}

/// sin ωu and cos ωu, and x = u/h, of each row from its u (column 0, which then holds x),
/// kWidth rows at a time in a vector V (I: the integer vector of its width). The quadrant
/// n = round(ωu/(π/2)) by the 1.5·2⁵² rounding trick, the rest r = ωu − n·π/2 with π/2 in
/// two parts (fdlibm's: n·kPio2Hi is exact for |n| < 2²⁰, the window's |ωu| ≤ 1.05π gives
/// |n| ≤ 2), then sin r and cos r by their Taylor series on |r| ≤ π/4 to r¹⁷ and r¹⁸ (< 2e-19),
/// and the quadrant's swap and signs as bit masks: every lane within an ulp or two of the
/// exact values, and no lane waits on another (the rotor it replaces took each crossing's
/// sin and cos from the one before, a multiply-add chain per crossing).
template <typename V, typename I, int kWidth>
[[gnu::always_inline]] inline void carrier_rows(double* base, int rows, double omega_rad_per_s, double inv_half) {
  constexpr int kRowsPer = CarrierMoments::kBlockRows;
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kRound = 6755399441055744.0;  // 1.5·2⁵²
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  // 1/k! with alternating signs, in r².
  constexpr double kS3 = -1.0 / 6.0, kS5 = 1.0 / 120.0, kS7 = -1.0 / 5040.0, kS9 = 1.0 / 362880.0,
                   kS11 = -1.0 / 39916800.0, kS13 = 1.0 / 6227020800.0, kS15 = -1.0 / 1307674368000.0,
                   kS17 = 1.0 / 355687428096000.0;
  constexpr double kC2 = -1.0 / 2.0, kC4 = 1.0 / 24.0, kC6 = -1.0 / 720.0, kC8 = 1.0 / 40320.0,
                   kC10 = -1.0 / 3628800.0, kC12 = 1.0 / 479001600.0, kC14 = -1.0 / 87178291200.0,
                   kC16 = 1.0 / 20922789888000.0, kC18 = -1.0 / 6402373705728000.0;
  for (int i = 0; i < rows; i += kWidth) {
    V u;
    std::memcpy(&u, base + i, sizeof u);
    const V theta = u * omega_rad_per_s;
    const V n = (theta * kTwoOverPi + kRound) - kRound;
    const V r = (theta - n * kPio2Hi) - n * kPio2Lo;
    const V r2 = r * r;
    const V sin_r =
        r + r * r2 * (kS3 + r2 * (kS5 + r2 * (kS7 + r2 * (kS9 + r2 * (kS11 + r2 * (kS13 + r2 * (kS15 + r2 * kS17)))))));
    const V cos_r =
        1.0 + r2 * (kC2 + r2 * (kC4 + r2 * (kC6 + r2 * (kC8 + r2 * (kC10 + r2 * (kC12 + r2 * (kC14 + r2 * (kC16 + r2 * kC18))))))));
    // Quadrant q = n mod 4: sin ωu = (sin r, cos r, −sin r, −cos r)[q], cos ωu = (cos r,
    // −sin r, −cos r, sin r)[q].
    const I q = __builtin_convertvector(n, I);
    const I swap = -(q & 1);             // all ones where q is odd
    const I sin_sign = (q & 2) << 62;    // the sign bit where q is 2 or 3
    const I cos_sign = ((q + 1) & 2) << 62;  // … where q is 1 or 2
    I sr;
    I cr;
    std::memcpy(&sr, &sin_r, sizeof sr);
    std::memcpy(&cr, &cos_r, sizeof cr);
    const I sin_bits = ((sr & ~swap) | (cr & swap)) ^ sin_sign;
    const I cos_bits = ((cr & ~swap) | (sr & swap)) ^ cos_sign;
    const V x = u * inv_half;
    std::memcpy(base + i, &x, sizeof x);
    std::memcpy(base + kRowsPer + i, &sin_bits, sizeof sin_bits);
    std::memcpy(base + 2 * kRowsPer + i, &cos_bits, sizeof cos_bits);
  }
}

/// A row's values (the block's columns) from its x, sin ωu, cos ωu and ψ, kWidth rows at a
/// time in a vector V: x¹ … x⁶, and the multiple angles from s and c by the double-angle rules
/// (each identity in the header then holds for these values exactly, up to rounding, cos² =
/// 1 − sin² to the carrier's rounding). Each lane is the scalar formula's value to the bit:
/// the same operations in the same order.
template <typename V, int kWidth>
[[gnu::always_inline]] inline void expand_rows(const double* base, int rows, double* block) {
  constexpr int kRowsPer = CarrierMoments::kBlockRows;
  static_assert(kRowsPer % kWidth == 0, "whole vectors fill a block");
  // (Vectors pass by reference: an AVX vector by value would change the lambdas' ABI.)
  const auto load = [&](int column, int i, V& v) {
    std::memcpy(&v, base + static_cast<std::ptrdiff_t>(column) * kRowsPer + i, sizeof v);
  };
  const auto store = [&](int column, int i, const V& v) {
    std::memcpy(block + static_cast<std::ptrdiff_t>(column) * kRowsPer + i, &v, sizeof v);
  };
  // Rows past `rows`, up to a whole vector, are computed from whatever the base holds there
  // and never summed.
  for (int i = 0; i < rows; i += kWidth) {
    V x;
    V s;
    V c;
    V psi;
    load(0, i, x);
    load(1, i, s);
    load(2, i, c);
    load(3, i, psi);
    V xp = x;
#pragma GCC unroll 8
    for (int p = 1; p <= kMaxPower; ++p) {
      store(p - 1, i, xp);
      xp *= x;
    }
    const V s_sq = s * s;
    const V cos2 = 1.0 - 2.0 * s_sq;
    const V sin2 = 2.0 * s * c;
    const V sin3 = s * (3.0 - 4.0 * s_sq);
    store(functionColumn(kCos2), i, cos2);
    store(functionColumn(kCos4), i, 2.0 * cos2 * cos2 - 1.0);
    store(functionColumn(kCos6), i, 1.0 - 2.0 * sin3 * sin3);
    store(functionColumn(kSin2), i, sin2);
    store(functionColumn(kSin4), i, 2.0 * sin2 * cos2);
    store(functionColumn(kSin1), i, s);
    store(functionColumn(kSin3), i, sin3);
    store(functionColumn(kCos1), i, c);
    store(functionColumn(kPsi), i, psi);
    store(functionColumn(kPsiSin1), i, psi * s);
    store(functionColumn(kPsiSin3), i, psi * sin3);
    store(functionColumn(kPsiCos1), i, psi * c);
  }
}

}  // namespace

namespace carrier_moments_kernel {

/// A block's three steps on one path: the carrier (when the rows carry u), the rows' values,
/// their sums.
template <typename V, typename I, int kWidth, int kChunk, bool kWide>
[[gnu::always_inline]] inline void block_moments(double* base, int rows, const CarrierPhase* phase, double* block,
                                                 double* out) {
  if (phase != nullptr) carrier_rows<V, I, kWidth>(base, rows, phase->omega_rad_per_s, phase->inv_half);
  expand_rows<V, kWidth>(base, rows, block);
  all_sums<kChunk, kWide>(block, rows, out);
}

// Four accumulators are eight SSE2 registers; six (the longest series' dot products at once)
// are six AVX2 registers.
void sums_portable(const double* block, int rows, double* out) { all_sums<4, false>(block, rows, out); }
void expand_portable(const double* base, int rows, double* block) { expand_rows<Pair, 2>(base, rows, block); }
void carrier_portable(double* base, int rows, double omega_rad_per_s, double inv_half) {
  carrier_rows<Pair, PairBits, 2>(base, rows, omega_rad_per_s, inv_half);
}
void moments_portable(double* base, int rows, const CarrierPhase* phase, double* block, double* out) {
  block_moments<Pair, PairBits, 2, 4, false>(base, rows, phase, block, out);
}

#if RLGC_CARRIER_MOMENTS_AVX2
__attribute__((target("avx2"))) void sums_avx2(const double* block, int rows, double* out) {
  all_sums<6, true>(block, rows, out);
}
__attribute__((target("avx2"))) void expand_avx2(const double* base, int rows, double* block) {
  expand_rows<Lanes, kLanes>(base, rows, block);
}
__attribute__((target("avx2"))) void carrier_avx2(double* base, int rows, double omega_rad_per_s, double inv_half) {
  carrier_rows<Lanes, LaneBits, kLanes>(base, rows, omega_rad_per_s, inv_half);
}
__attribute__((target("avx2"))) void moments_avx2(double* base, int rows, const CarrierPhase* phase, double* block,
                                                  double* out) {
  block_moments<Lanes, LaneBits, kLanes, 6, true>(base, rows, phase, block, out);
}
bool avx2_available() {
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
}
#else
void sums_avx2(const double* block, int rows, double* out) { sums_portable(block, rows, out); }
void expand_avx2(const double* base, int rows, double* block) { expand_portable(base, rows, block); }
void carrier_avx2(double* base, int rows, double omega_rad_per_s, double inv_half) {
  carrier_portable(base, rows, omega_rad_per_s, inv_half);
}
bool avx2_available() { return false; }
#endif

void sums(const double* block, int rows, double* out) {
  if (avx2_available()) {
    sums_avx2(block, rows, out);
  } else {
    sums_portable(block, rows, out);
  }
}

void moments(double* base, int rows, const CarrierPhase* phase, double* block, double* out) {
#if RLGC_CARRIER_MOMENTS_AVX2
  if (avx2_available()) {
    moments_avx2(base, rows, phase, block, out);
    return;
  }
#endif
  moments_portable(base, rows, phase, block, out);
}

}  // namespace carrier_moments_kernel

CarrierMoments::Sums& CarrierMoments::Sums::operator+=(const Sums& o) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += o.v[i];
  return *this;
}

void CarrierMoments::Sums::add_scaled(const Sums& o, double k) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += k * o.v[i];
}

void CarrierMoments::add(double x, double s, double c, double psi_rad) {
  assert(!phase_ && "with the carrier, every row of a block is formed from its u (add_phases)");
  // The row's four inputs; its values are formed a block at a time (expand_rows), in vectors.
  const auto i = static_cast<std::size_t>(rows_);
  constexpr auto kRows = static_cast<std::size_t>(kBlockRows);
  base_[i] = x;
  base_[kRows + i] = s;
  base_[2 * kRows + i] = c;
  base_[3 * kRows + i] = psi_rad;
  if (++rows_ == kBlockRows) flush();
}

std::size_t CarrierMoments::add_phases(const Crossing* crossings, std::size_t count, std::size_t stride,
                                       double centre_s, double psi_ref_rad) {
  assert(phase_ && "add_phases needs the carrier (CarrierMoments(omega, h))");
  constexpr auto kRows = static_cast<std::size_t>(kBlockRows);
  double* const u = base_.data();
  double* const psi = base_.data() + 3 * kRows;
  auto rows = static_cast<std::size_t>(rows_);
  // The rows ⌈count/stride⌉, a block's room at a time: the copy's loop then tests nothing but
  // its count (with a test for a full block per row it took ≈ 15 instructions a row).
  const std::size_t total = count == 0 ? 0 : (count - 1) / stride + 1;
  // By index, not by a pointer stepped by the stride: after the last row that pointer would
  // lie past the array's end (undefined even unread).
  std::size_t k = 0;
  for (std::size_t added = 0; added < total;) {
    const std::size_t n = std::min(kRows - rows, total - added);
    for (std::size_t i = 0; i < n; ++i, k += stride) {
      u[rows + i] = crossings[k].time_s - centre_s;
      psi[rows + i] = crossings[k].psi_rad - psi_ref_rad;
    }
    rows += n;
    added += n;
    if (rows == kRows) {
      rows_ = kBlockRows;
      flush();
      rows = 0;
    }
  }
  rows_ = static_cast<int>(rows);
  return total;
}

void CarrierMoments::flush() {
  if (rows_ == 0) return;
  // The kernel forms whole vectors of rows (at most four lanes): the lanes past the last row
  // are formed from zeros, not from whatever the storage held, and never summed.
  constexpr int kWidest = 4;
  for (int r = rows_; r % kWidest != 0; ++r) {
    for (int c = 0; c < kInputs; ++c) base_[static_cast<std::size_t>(c * kBlockRows + r)] = 0.0;
  }
  Sums b;
  carrier_moments_kernel::moments(base_.data(), rows_, phase_ ? &*phase_ : nullptr, block_.data(), b.v.data());
  run_ += b;
  rows_ = 0;
}

CarrierMoments::Sums CarrierMoments::end_run() {
  flush();
  total_ += run_;
  const Sums out = run_;
  run_ = Sums{};
  return out;
}

void CarrierMoments::reset() {
  rows_ = 0;
  run_ = Sums{};
  total_ = Sums{};
}

namespace {
/// The series of Σ x^p·f and of Σ x^p·f·ψ for each carrier, in Carrier's order.
constexpr std::array<Series, 4> kSingleSeries = {kOne, kSin1, kCos1, kSin3};
constexpr std::array<Series, 4> kWithPsiSeries = {kPsi, kPsiSin1, kPsiCos1, kPsiSin3};
}  // namespace

double CarrierMoments::product(const Sums& s, Carrier f, int p, Carrier g, int q) {
  if (f > g) return product(s, g, q, f, p);
  const int n = p + q;
  switch (f) {
    case Carrier::one:
      return at(s, kSingleSeries[static_cast<std::size_t>(g)], n);
    case Carrier::sin1:
      switch (g) {
        case Carrier::sin1: return 0.5 * (at(s, kOne, n) - at(s, kCos2, n));
        case Carrier::cos1: return 0.5 * at(s, kSin2, n);
        case Carrier::sin3: return 0.5 * (at(s, kCos2, n) - at(s, kCos4, n));
        case Carrier::one: break;
      }
      break;
    case Carrier::cos1:
      switch (g) {
        case Carrier::cos1: return 0.5 * (at(s, kOne, n) + at(s, kCos2, n));
        case Carrier::sin3: return 0.5 * (at(s, kSin4, n) + at(s, kSin2, n));
        case Carrier::one:
        case Carrier::sin1: break;
      }
      break;
    case Carrier::sin3:
      return 0.5 * (at(s, kOne, n) - at(s, kCos6, n));
  }
  assert(false && "carriers ordered above");
  return 0.0;
}

double CarrierMoments::single(const Sums& s, Carrier f, int p) {
  return at(s, kSingleSeries[static_cast<std::size_t>(f)], p);
}

double CarrierMoments::with_psi(const Sums& s, Carrier f, int p) {
  return at(s, kWithPsiSeries[static_cast<std::size_t>(f)], p);
}

}  // namespace rlgc
