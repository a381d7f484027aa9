// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Chunk payloads: events delta-encoded as varints, truth as fixed records; then zstd.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/event.hpp"
#include "rlgc/core/truth.hpp"
#include "rlgc/replay/format.hpp"

// zstd's context types (zstd.h stays out of this header).
struct ZSTD_CCtx_s;
struct ZSTD_DCtx_s;

namespace rlgc::rec {

/// Each event becomes one varint of (Δtick << 5 | min(channel, 15) << 1 | edge), Δtick from
/// the previous event (the first from first_tick); channel ≥ 15 is escaped by a second
/// varint holding the channel.
void encode_events(std::span<const CrossingEvent> events, Tick first_tick, std::vector<std::uint8_t>& out);
/// False if the payload does not hold exactly `count` well-formed events.
bool decode_events(std::span<const std::uint8_t> payload, Tick first_tick, std::uint32_t count,
                   std::vector<CrossingEvent>& out);

void encode_gaps(std::span<const StreamGap> gaps, std::vector<std::uint8_t>& out);
bool decode_gaps(std::span<const std::uint8_t> payload, std::uint32_t count, std::vector<StreamGap>& out);

void encode_turnarounds(std::span<const TurnaroundTruth> t, std::vector<std::uint8_t>& out);
bool decode_turnarounds(std::span<const std::uint8_t> payload, std::uint32_t count,
                        std::vector<TurnaroundTruth>& out);
void encode_error_samples(std::span<const ErrorSample> s, std::vector<std::uint8_t>& out);
bool decode_error_samples(std::span<const std::uint8_t> payload, std::uint32_t count,
                          std::vector<ErrorSample>& out);

/// The turnaround table (what a compensator made of each turnaround), fixed records.
void encode_results(std::span<const TurnaroundRecord> r, std::vector<std::uint8_t>& out);
bool decode_results(std::span<const std::uint8_t> payload, std::uint32_t count,
                    std::vector<TurnaroundRecord>& out);

void encode_index(std::span<const IndexEntry> entries, std::vector<std::uint8_t>& out);
bool decode_index(std::span<const std::uint8_t> payload, std::uint32_t count, std::vector<IndexEntry>& out);

/// A turnaround-table index part: the offset of the part before it (kNoChunk for the first),
/// then its entries.
void encode_table_index(std::uint64_t previous_part, std::span<const IndexEntry> entries, std::vector<std::uint8_t>& out);
bool decode_table_index(std::span<const std::uint8_t> payload, std::uint32_t count, std::uint64_t& previous_part,
                        std::vector<IndexEntry>& out);

/// The end chunk: `count` u64 values (2 from writers before the table index, 3 since).
void encode_end(const EndRecord& end, std::vector<std::uint8_t>& out);
bool decode_end(std::span<const std::uint8_t> payload, std::uint32_t count, EndRecord& out);

/// zstd with one context kept for every chunk: the one-shot calls make and free a context
/// per call (a 1 MB allocation, fresh pages to fault in, at every chunk of a recording).
class ChunkCompressor {
 public:
  ChunkCompressor();
  /// Into `out` (resized); throws std::runtime_error on a codec failure.
  void compress(std::span<const std::uint8_t> raw, int level, std::vector<std::uint8_t>& out);

 private:
  struct Free {
    void operator()(ZSTD_CCtx_s* c) const;
  };
  std::unique_ptr<ZSTD_CCtx_s, Free> ctx_;
};

class ChunkDecompressor {
 public:
  ChunkDecompressor();
  /// False if the data is not a valid frame of exactly `raw_size` bytes.
  bool decompress(std::span<const std::uint8_t> stored, std::uint32_t raw_size, std::vector<std::uint8_t>& out);

 private:
  struct Free {
    void operator()(ZSTD_DCtx_s* c) const;
  };
  std::unique_ptr<ZSTD_DCtx_s, Free> ctx_;
};

std::uint64_t hash64(std::span<const std::uint8_t> bytes);

/// Little-endian serialisation of the fixed chunk header, with its own hash at the end.
std::array<std::uint8_t, kChunkHeaderSize> pack_header(const ChunkHeader& h);
/// False if the magic or the header hash is wrong.
bool unpack_header(std::span<const std::uint8_t, kChunkHeaderSize> bytes, ChunkHeader& h);

}  // namespace rlgc::rec
