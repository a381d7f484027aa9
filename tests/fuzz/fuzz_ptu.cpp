// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target: any bytes as a PicoQuant PTU file, through header parsing and records.
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

#include "rlgc/replay/ptu_source.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/rlgc_fuzz_ptu_" + std::to_string(::getpid()) + ".ptu";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    rlgc::rec::PtuSource src(path, rlgc::rec::parse_ptu_map("0:A+,1:A-,2:B+,3:B-,4:P,5:1.A"));
    rlgc::EventBlock block;
    int blocks = 0;
    while (src.read(block) && ++blocks < 64) {
    }
  } catch (const rlgc::rec::PtuError&) {
  }
  return 0;
}
