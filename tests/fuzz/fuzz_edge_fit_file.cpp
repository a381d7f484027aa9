// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target: any bytes as an edge-fit cache. The header is taken as the bytes say (so
// that the blocks behind it are read); the reader must end the feed, never crash, and never
// allocate without bound.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

#include "rlgc/replay/edge_fit_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/rlgc_fuzz_edge_fits_" + std::to_string(::getpid()) + ".efit";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  rlgc::rec::EdgeFitHeader h;
  constexpr std::size_t kHeaderFields = 32;  // magic, version, gyro, the two fingerprints
  if (size >= kHeaderFields) {
    std::memcpy(&h.gyro, data + 12, sizeof h.gyro);
    std::memcpy(&h.source_fingerprint, data + 16, sizeof h.source_fingerprint);
    std::memcpy(&h.algorithm_id, data + 24, sizeof h.algorithm_id);
  }
  std::string why;
  if (auto reader = rlgc::rec::EdgeFitReader::open(path, h, why)) {
    std::uint64_t taken = 0;
    while (const rlgc::EdgeFit* f = reader->peek()) {
      taken += f->runs;
      reader->pop();
    }
    (void)taken;
  }
  return 0;
}
