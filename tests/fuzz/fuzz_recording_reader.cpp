// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target: any bytes as a recording. The reader must report, never crash, and
// never allocate without bound.
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

#include "rlgc/replay/recording_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/rlgc_fuzz_recording_" + std::to_string(::getpid()) + ".rlg";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    rlgc::rec::RecordingReader reader(path);
    rlgc::rec::ChunkData chunk;
    std::size_t events = 0;
    while (reader.next(chunk)) events += chunk.events.size();
    (void)events;
    // The table index, found from the end: its links and entries are untrusted too.
    constexpr std::size_t kMaxChunksRead = 1000;  // keeps an iteration short
    std::string why;
    if (const auto index = reader.table_index(why)) {
      for (std::size_t i = 0; i < index->size() && i < kMaxChunksRead; ++i) (void)reader.read_chunk_at((*index)[i].offset, chunk);
    }
  } catch (const rlgc::rec::RecordingError&) {
  }
  return 0;
}
