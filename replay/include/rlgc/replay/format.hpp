// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The rlgc recording format, version 1 (docs/recording-format.md is the specification).
#include <array>
#include <cstdint>
#include <optional>

namespace rlgc::rec {

/// PNG-style magic: a high byte, the name, CR LF, ^Z, LF — text-mode transfers and
/// truncation to 7 bits are caught at once.
inline constexpr std::array<std::uint8_t, 8> kFileMagic{0x89, 'R', 'L', 'G', '\r', '\n', 0x1a, '\n'};
inline constexpr std::uint16_t kFormatVersion = 1;
inline constexpr std::array<std::uint8_t, 4> kChunkMagic{'C', 'H', 'K', '1'};

enum class ChunkType : std::uint8_t {
  events = 1,           ///< card events, delta-encoded
  gap = 2,              ///< the source lost data between two ticks
  drop = 3,             ///< the writer itself dropped events (disk too slow)
  truth_turnarounds = 4,  ///< simulator truth: TurnaroundTruth records
  truth_errors = 5,     ///< simulator truth: ErrorSample records
  index = 6,            ///< offsets of this file's events chunks (a linear scan rebuilds it)
  end = 7,              ///< clean close: totals
  turnarounds = 8,      ///< the session's turnaround table: what its first compensator made of each turnaround
  /// Offsets of the turnaround table's chunks, in parts linked backwards; the end chunk points
  /// at the last part, so a closed file's table is found from its end in a few reads.
  table_index = 9,
};

enum class Codec : std::uint8_t { raw = 0, zstd = 1 };

/// Fixed part of every chunk, little-endian, 60 bytes.
struct ChunkHeader {
  ChunkType type = ChunkType::events;
  Codec codec = Codec::zstd;
  std::uint64_t sequence = 0;
  std::uint64_t first_tick = 0;
  std::uint64_t last_tick = 0;
  std::uint32_t count = 0;        ///< records in the payload
  std::uint32_t raw_size = 0;     ///< payload bytes before compression
  std::uint32_t stored_size = 0;  ///< payload bytes in the file
  std::uint64_t payload_hash = 0; ///< XXH3-64 of the stored payload
};
inline constexpr std::size_t kChunkHeaderSize = 60;
/// "No such chunk" in a chunk offset field (a table-index part's link, the end chunk's pointer).
inline constexpr std::uint64_t kNoChunk = ~std::uint64_t{0};

/// One index entry: where a chunk (events, or the turnaround table's) is and what it covers.
struct IndexEntry {
  std::uint64_t offset = 0;
  std::uint64_t first_tick = 0;
  std::uint64_t last_tick = 0;
  std::uint32_t count = 0;
  friend bool operator==(const IndexEntry&, const IndexEntry&) = default;
};

/// What the end chunk says: the file's totals and, from writers that keep one, where the
/// last part of its turnaround-table index is (kNoChunk: no table; nullopt: not said).
struct EndRecord {
  std::uint64_t events_written = 0;
  std::uint64_t events_dropped = 0;
  std::optional<std::uint64_t> table_index_offset;
};

/// Largest payload a reader accepts: bounds memory on a corrupt size field.
inline constexpr std::uint32_t kMaxPayload = 64U << 20U;

}  // namespace rlgc::rec
