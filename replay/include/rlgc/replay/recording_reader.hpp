// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Reads a recording chunk by chunk, checking every checksum. A bad chunk is reported and
// skipped (the scan resynchronises on the next chunk magic); the end of the file is reported
// with where and why it ends: a clean close, or cut short (crash, kill, full disk).
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/defaults.hpp"
#include "rlgc/core/event_block.hpp"
#include "rlgc/replay/chunk_codec.hpp"
#include "rlgc/replay/format.hpp"
#include "rlgc/replay/recording_metadata.hpp"

namespace rlgc::rec {

/// A file that cannot be read as a recording at all: one clear sentence.
struct RecordingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ChunkData {
  ChunkHeader header;
  std::vector<CrossingEvent> events;
  std::vector<StreamGap> gaps;  ///< gap and drop chunks
  std::vector<TurnaroundTruth> turnarounds;
  std::vector<ErrorSample> error_samples;
  std::vector<IndexEntry> index;  ///< index chunk, or a part of the turnaround table's index
  std::uint64_t previous_part = kNoChunk;  ///< a table-index part: the part before it
  EndRecord end;  ///< end chunk
  std::vector<TurnaroundRecord> results;  ///< turnaround-table chunk
  std::uint64_t offset = 0;  ///< byte offset of the chunk in the file
};

struct ReadDiagnostics {
  std::uint64_t chunks_ok = 0;
  std::uint64_t chunks_bad = 0;
  std::uint64_t chunks_skipped = 0;   ///< passed over by a filter, unread
  std::vector<std::string> problems;  ///< one line per bad chunk or resync
  bool clean_end = false;             ///< the end chunk was read
  std::string end_reason;             ///< how the file ends
  std::uint64_t end_offset = 0;
};

namespace detail {
/// A file descriptor that closes itself (move-only).
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd();
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept;
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_ = -1;
};
}  // namespace detail

class RecordingReader {
 public:
  /// Throws RecordingError: missing file, not a recording, truncated or corrupt header,
  /// a newer format version, metadata without a usable channel map and gyros.
  explicit RecordingReader(const std::string& path);

  [[nodiscard]] const RecordingMetadata& metadata() const { return metadata_; }
  /// The metadata exactly as stored (keys a later rlgc added included).
  [[nodiscard]] const nlohmann::json& raw_metadata() const { return raw_metadata_; }
  [[nodiscard]] CardClock clock() const { return CardClock{metadata_.clock_hz > 0.0 ? metadata_.clock_hz : defaults::kClock_hz}; }
  /// The next good chunk, or nullopt at the end of the file (see diagnostics()).
  std::optional<ChunkData> next();
  /// The same into `out`, reusing its buffers (no allocation per chunk once warm); false at
  /// the end of the file.
  bool next(ChunkData& out);
  /// Only the chunks `wanted` accepts by their header: the others' payloads are passed over
  /// unread (a walk over an overnight file reads its headers alone).
  using ChunkFilter = std::function<bool(const ChunkHeader&)>;
  bool next(ChunkData& out, const ChunkFilter& wanted);
  [[nodiscard]] const ReadDiagnostics& diagnostics() const { return diag_; }

  /// The turnaround table's chunks as the file's own index lists them (in file order), found
  /// from the end chunk in a few reads, independent of the walk by next(). Empty: the file
  /// says it holds no table. nullopt when there is no usable index — the file was not closed
  /// by its writer, an older writer kept none, or the index is damaged — with why in `why`;
  /// a walk over the chunk headers then finds the table instead.
  std::optional<std::vector<IndexEntry>> table_index(std::string& why);
  /// Reads and checks the chunk whose header is at `offset` (an index entry's), as next()
  /// would; false if no good chunk is there (why in diagnostics().problems).
  bool read_chunk_at(std::uint64_t offset, ChunkData& out);
  /// The same for a header already read there by read_header_at (its payload only is read).
  bool read_chunk_at(std::uint64_t offset, const ChunkHeader& header, ChunkData& out);
  /// The header at `offset` only; false if none that checks out is there.
  bool read_header_at(std::uint64_t offset, ChunkHeader& out) const;

 private:
  bool resync();
  /// Reads, checks and decodes the payload of the chunk `h` whose header is at `offset`.
  bool load(const ChunkHeader& h, std::uint64_t offset, ChunkData& c);
  void clear(ChunkData& c) const;
  /// read_chunk_at's failure: `c` cleared, the bad chunk counted and said; returns false.
  bool no_chunk_at(std::uint64_t offset, ChunkData& c);
  /// Offset of the end chunk if the file ends with one (kNoChunk otherwise).
  [[nodiscard]] std::uint64_t find_end_chunk() const;
  /// Up to `n` bytes at `offset` (pread; fewer at the end of the file or on an I/O error).
  std::size_t read_up_to(void* into, std::size_t n, std::uint64_t offset) const;
  /// Exactly `n` bytes at `offset`; false on a short read or an I/O error.
  bool read_at(void* into, std::size_t n, std::uint64_t offset) const;
  // Reused across chunks: allocating these per chunk cost more than decoding.
  std::vector<std::uint8_t> stored_;
  std::vector<std::uint8_t> raw_;
  ChunkDecompressor decompressor_;

  std::string path_;
  // The file is read by offset: one system call per chunk header and per payload, where a
  // stream refilled its buffer after every seek (a header walk over a 15-minute three-gyro
  // file took 1.9 s, an lseek and an 8 KiB read per chunk).
  detail::Fd fd_;
  std::uint64_t file_size_ = 0;
  std::uint64_t pos_ = 0;
  std::uint64_t first_chunk_at_ = 0;  // just after the file header
  nlohmann::json raw_metadata_;
  RecordingMetadata metadata_;
  ReadDiagnostics diag_;
  bool done_ = false;
};

}  // namespace rlgc::rec
