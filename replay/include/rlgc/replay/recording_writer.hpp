// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Writes a session to a recording on its own thread. push() never waits for the disk: if the
// writer falls behind by more than the queue's capacity, the block is dropped, counted, and
// marked in the file as a drop chunk. At most flush_interval_s of data (by card time) sits
// unwritten at any moment; the fsync policy decides what survives a power cut as well.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/event_block.hpp"
#include "rlgc/replay/chunk_codec.hpp"
#include "rlgc/replay/format.hpp"
#include "rlgc/replay/recording_metadata.hpp"

namespace rlgc::rec {

enum class FsyncPolicy { never, chunk, close };

struct WriterOptions {
  double flush_interval_s = 0.1;            ///< cut a chunk after this much card time
  std::size_t max_chunk_events = 1U << 16U; ///< or this many events
  std::size_t queue_capacity_events = 1U << 24U;
  FsyncPolicy fsync = FsyncPolicy::close;
  int zstd_level = 3;
  /// Rotation for long soaks: start a new file once this many bytes (0: never) or this much
  /// card time (0: never) is in the current one. Each part is a complete recording; part n
  /// of "run.rlg" is "run.n.rlg" and says "part": n in its metadata.
  std::uint64_t rotate_bytes = 0;
  double rotate_s = 0.0;
  /// Events chunks per index chunk (128 KiB of entries, ≈ 3 minutes of a paced three-gyro
  /// session): the index of an overnight file is written in parts instead of held to the end.
  /// Parts of 65 536 (2 MiB) made the writer's memory step up by 3 MB when the first was
  /// encoded and compressed, 55 minutes into a paced session.
  std::size_t index_entries_per_chunk = std::size_t{1} << 12U;
  /// The turnaround table's chunks: cut after this much card time (a range of an overnight
  /// run is found by walking chunk headers: one per second keeps that walk short).
  double results_interval_s = 1.0;
  /// Turnaround-table chunks per part of the table's index (4096: about 68 minutes of
  /// card time, 128 KiB): the parts are linked backwards from the end chunk, so a span of a
  /// closed overnight file is found in a few reads, and the writer holds one part at most.
  std::size_t table_index_entries_per_chunk = std::size_t{1} << 12U;
};

/// The path of part `part` of a rotated recording (part 0 is `path` itself).
std::string part_path(const std::string& path, unsigned part);

struct WriterStats {
  std::uint64_t events_written = 0;
  std::uint64_t events_dropped = 0;
  std::uint64_t results_written = 0;  ///< turnaround-table rows
  std::uint64_t results_dropped = 0;
  std::uint64_t chunks = 0;
  std::uint64_t bytes = 0;
  std::size_t max_queue_events = 0;
  unsigned files = 1;  ///< parts written (rotation)
  std::string error;  ///< first I/O error; empty while healthy
};

class RecordingWriter {
 public:
  /// Creates the file and writes its header; throws std::runtime_error naming the path.
  RecordingWriter(const std::string& path, const RecordingMetadata& metadata, CardClock clock,
                  WriterOptions options = {});
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  enum class PushMode {
    drop_if_full,  ///< a live source: never wait for the disk
    wait_if_full,  ///< a file being converted: wait for room, lose nothing
  };
  /// Queues a copy of the block. Returns false if it was dropped (queue full, writer failed
  /// or closing).
  bool push(const EventBlock& block, PushMode mode = PushMode::drop_if_full);
  /// Queues rows of the turnaround table (TurnaroundRecord, the session's first compensator's),
  /// written in their own chunks; the same queue, so a full one drops them (counted).
  bool push_results(std::span<const TurnaroundRecord> rows, PushMode mode = PushMode::drop_if_full);
  /// Drains the queue, writes the end chunk, syncs per policy, joins the thread. Idempotent.
  WriterStats close();
  [[nodiscard]] WriterStats stats() const;

 private:
  struct Item {
    EventBlock block;
    std::vector<TurnaroundRecord> results;
    bool drop_marker = false;
    Tick drop_from = 0;
    Tick drop_to = 0;
    std::uint64_t dropped = 0;
  };

  void run();
  void open_file(const std::string& path);
  void write_end_and_sync();
  void maybe_rotate();
  void absorb(Item& item);
  void cut_chunk();
  void cut_results();
  bool wait_for_room(std::unique_lock<std::mutex>& lock, std::size_t n, PushMode mode);
  void write_chunk(ChunkType type, Tick first_tick, Tick last_tick, std::uint32_t count,
                   const std::vector<std::uint8_t>& raw);
  void fail(const std::string& what);

  int fd_ = -1;
  std::string path_;        // the first part's path
  std::string file_path_;   // the part being written
  nlohmann::json metadata_;
  std::uint64_t file_bytes_ = 0;
  std::uint64_t file_events_written_ = 0;
  std::uint64_t file_events_dropped_ = 0;
  Tick file_first_tick_ = 0;
  ChunkCompressor compressor_;
  std::vector<std::uint8_t> stored_;  // the chunk being written, compressed (reused)
  std::vector<IndexEntry> index_;  // this file's events chunks since its last index chunk
  void write_index();
  std::vector<IndexEntry> table_index_;  // this file's turnaround-table chunks since its last table-index part
  std::uint64_t last_table_index_at_ = kNoChunk;  // offset of that part (kNoChunk: none yet)
  void write_table_index();
  bool file_has_events_ = false;
  CardClock clock_;
  WriterOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable room_;  // the queue has room again (wait_if_full)
  std::deque<Item> queue_;
  std::size_t queued_events_ = 0;
  bool closing_ = false;
  bool closed_ = false;
  WriterStats stats_;

  // Writer-thread state.
  std::vector<CrossingEvent> pending_events_;
  std::vector<TurnaroundTruth> pending_turns_;
  std::vector<ErrorSample> pending_errors_;
  std::vector<TurnaroundRecord> pending_results_;
  std::uint64_t sequence_ = 0;
  std::size_t backlog_since_trim_ = 0;  // deepest queue (events) since memory was last handed back
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

}  // namespace rlgc::rec
