// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Fixed-width little-endian fields of the recording's and the edge-fit cache's records (the
// files read the same on any host).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace rlgc::rec::le {

template <typename T>
void put(T v, std::uint8_t* p) {
  for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i));
}

template <typename T>
T get(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return static_cast<T>(v);
}

inline void put_f64(double d, std::uint8_t* p) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &d, sizeof bits);
  put(bits, p);
}

inline double get_f64(const std::uint8_t* p) {
  const auto bits = get<std::uint64_t>(p);
  double d = 0.0;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

inline void put_f64(double d, std::vector<std::uint8_t>& out) {
  std::uint8_t b[8];
  put_f64(d, b);
  out.insert(out.end(), b, b + 8);
}

inline void put_u64(std::uint64_t v, std::vector<std::uint8_t>& out) {
  std::uint8_t b[8];
  put(v, b);
  out.insert(out.end(), b, b + 8);
}

}  // namespace rlgc::rec::le
