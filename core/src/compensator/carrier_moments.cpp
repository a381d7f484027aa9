// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/carrier_moments.hpp"

#include <cassert>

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

/// The sums of a block's rows (the full block, or its first rows).
template <typename Rows>
void block_sums(const Eigen::MatrixBase<Rows>& b, CarrierMoments::Sums& out) {
  out.v[static_cast<std::size_t>(kOffset[kOne])] = static_cast<double>(b.rows());
  for (int p = 1; p <= kMaxPower; ++p) out.v[static_cast<std::size_t>(kOffset[kOne] + p)] = b.col(p - 1).sum();
  for (int s = kOne + 1; s < kSeries; ++s) {
    const auto f = b.col(functionColumn(s));
    const auto o = static_cast<std::size_t>(kOffset[static_cast<std::size_t>(s)]);
    out.v[o] = f.sum();
    for (int p = 1; p < kLength[static_cast<std::size_t>(s)]; ++p) {
      out.v[o + static_cast<std::size_t>(p)] = b.col(p - 1).dot(f);
    }
  }
}

}  // namespace

CarrierMoments::Sums& CarrierMoments::Sums::operator+=(const Sums& o) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += o.v[i];
  return *this;
}

void CarrierMoments::Sums::add_scaled(const Sums& o, double k) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] += k * o.v[i];
}

void CarrierMoments::add(double x, double s, double c, double psi_rad) {
  auto r = block_.row(rows_);
  double xp = x;
  for (int p = 1; p <= kMaxPower; ++p) {
    r[p - 1] = xp;
    xp *= x;
  }
  // The multiple angles from s and c by the double-angle rules; each identity in the header
  // then holds for these values exactly (up to rounding), cos² = 1 − sin² to the rotor's
  // normalisation.
  const double s_sq = s * s;
  const double cos2 = 1.0 - 2.0 * s_sq;
  const double sin2 = 2.0 * s * c;
  const double sin3 = s * (3.0 - 4.0 * s_sq);
  r[functionColumn(kCos2)] = cos2;
  r[functionColumn(kCos4)] = 2.0 * cos2 * cos2 - 1.0;
  r[functionColumn(kCos6)] = 1.0 - 2.0 * sin3 * sin3;
  r[functionColumn(kSin2)] = sin2;
  r[functionColumn(kSin4)] = 2.0 * sin2 * cos2;
  r[functionColumn(kSin1)] = s;
  r[functionColumn(kSin3)] = sin3;
  r[functionColumn(kCos1)] = c;
  r[functionColumn(kPsi)] = psi_rad;
  r[functionColumn(kPsiSin1)] = psi_rad * s;
  r[functionColumn(kPsiSin3)] = psi_rad * sin3;
  r[functionColumn(kPsiCos1)] = psi_rad * c;
  if (++rows_ == kBlockRows) flush();
}

void CarrierMoments::flush() {
  if (rows_ == 0) return;
  Sums b;
  if (rows_ == kBlockRows) {
    block_sums(block_, b);
  } else {
    block_sums(block_.topRows(rows_), b);
  }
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
