// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/recording_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <fcntl.h>
#include <malloc.h>
#include <sys/uio.h>
#include <unistd.h>

#include "rlgc/replay/chunk_codec.hpp"

namespace rlgc::rec {
namespace {

/// Writes all of a buffer list; false with errno set on failure (EFBIG, ENOSPC, EIO…).
bool write_all(int fd, std::vector<iovec> iov) {
  std::size_t first = 0;
  while (first < iov.size()) {
    const ssize_t n = ::writev(fd, &iov[first], static_cast<int>(iov.size() - first));
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    auto left = static_cast<std::size_t>(n);
    while (first < iov.size() && left >= iov[first].iov_len) {
      left -= iov[first].iov_len;
      ++first;
    }
    if (first < iov.size()) {
      iov[first].iov_base = static_cast<char*>(iov[first].iov_base) + left;
      iov[first].iov_len -= left;
    }
  }
  return true;
}

/// A backlog this deep (events; 16 bytes each in the queue's copies) that has drained is
/// handed back to the system: malloc keeps freed blocks for reuse, so without this a session's
/// RSS is its recorder's deepest backlog so far — a paced session, whose writer falls behind
/// only now and then (a busy disk, a busy core), met a new deepest one every so often and its
/// RSS crept up with wall time (measured, heaptrack: the queue's copies were its peak heap).
constexpr std::size_t kTrimBacklog_events = std::size_t{1} << 17U;

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

std::string part_path(const std::string& path, unsigned part) {
  if (part == 0) return path;
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + "." + std::to_string(part);
  }
  return path.substr(0, dot) + "." + std::to_string(part) + path.substr(dot);
}

RecordingWriter::RecordingWriter(const std::string& path, const RecordingMetadata& metadata,
                                 CardClock clock, WriterOptions options)
    : path_(path), metadata_(metadata.to_json()), clock_(clock), options_(options) {
  metadata_["format_version"] = kFormatVersion;
  metadata_["clock_hz"] = clock.rate_hz;
  if (!metadata_.contains("start_time_utc")) metadata_["start_time_utc"] = utc_now();
  // The index parts' memory (128 KB each) is written once here, so that it is resident from
  // the start: filled as chunks come (parts of 65 536 entries, 2 MB, at 23 events chunks a
  // second in a paced three-gyro session, had their pages touched over 48 minutes: RSS crept).
  index_.resize(std::max<std::size_t>(options_.index_entries_per_chunk, 1));
  table_index_.resize(std::max<std::size_t>(options_.table_index_entries_per_chunk, 1));
  open_file(path);
  thread_ = std::thread([this] { run(); });
}

void RecordingWriter::open_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  nlohmann::json header = metadata_;
  header["part"] = stats_.files - 1;
  const std::string text = header.dump();
  std::vector<std::uint8_t> head(kFileMagic.begin(), kFileMagic.end());
  head.push_back(static_cast<std::uint8_t>(kFormatVersion & 0xffU));
  head.push_back(static_cast<std::uint8_t>(kFormatVersion >> 8U));
  head.push_back(0);
  head.push_back(0);
  const auto len = static_cast<std::uint32_t>(text.size());
  for (int i = 0; i < 4; ++i) head.push_back(static_cast<std::uint8_t>(len >> (8 * i)));
  head.insert(head.end(), text.begin(), text.end());
  const std::uint64_t h = hash64(std::span(head.data() + kFileMagic.size(), head.size() - kFileMagic.size()));
  for (int i = 0; i < 8; ++i) head.push_back(static_cast<std::uint8_t>(h >> (8 * i)));
  if (!write_all(fd, {iovec{head.data(), head.size()}})) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("cannot write '" + path + "': " + why);
  }
  fd_ = fd;
  file_path_ = path;
  file_bytes_ = head.size();
  file_events_written_ = 0;
  file_events_dropped_ = 0;
  file_has_events_ = false;
  sequence_ = 0;
  index_.clear();
  table_index_.clear();
  last_table_index_at_ = kNoChunk;
  const std::lock_guard lock(mutex_);
  stats_.bytes += head.size();
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (...) {  // a destructor must not throw; close() reported through stats
  }
}

bool RecordingWriter::wait_for_room(std::unique_lock<std::mutex>& lock, std::size_t n, PushMode mode) {
  const bool waiting = mode == PushMode::wait_if_full;
  // A push larger than the whole queue still goes in once the queue is empty, if waiting.
  auto fits = [&] { return queued_events_ + n <= options_.queue_capacity_events || (waiting && queued_events_ == 0); };
  if (waiting) room_.wait(lock, [&] { return failed_ || closing_ || fits(); });
  return !failed_ && !closing_ && fits();
}

bool RecordingWriter::push(const EventBlock& block, PushMode mode) {
  std::unique_lock lock(mutex_);
  const std::size_t n = block.events.size();
  const bool room = wait_for_room(lock, n, mode);
  if (closing_) return false;
  if (!room) {
    // Never wait for the disk: drop, count, and leave a marker so the file says so.
    stats_.events_dropped += n;
    if (!block.events.empty()) {
      Item marker;
      marker.drop_marker = true;
      marker.drop_from = block.events.front().tick;
      marker.drop_to = block.events.back().tick;
      marker.dropped = n;
      queue_.push_back(std::move(marker));
      wake_.notify_one();
    }
    return false;
  }
  queue_.push_back(Item{block, {}});
  queued_events_ += n;
  stats_.max_queue_events = std::max(stats_.max_queue_events, queued_events_);
  wake_.notify_one();
  return true;
}

bool RecordingWriter::push_results(std::span<const TurnaroundRecord> rows, PushMode mode) {
  if (rows.empty()) return true;
  std::unique_lock lock(mutex_);
  // A row counts as one event against the queue's capacity (it is a few times larger, and
  // hundreds of times rarer).
  const bool room = wait_for_room(lock, rows.size(), mode);
  if (closing_) return false;
  if (!room) {
    stats_.results_dropped += rows.size();
    return false;
  }
  Item item;
  item.results.assign(rows.begin(), rows.end());
  queue_.push_back(std::move(item));
  queued_events_ += rows.size();
  stats_.max_queue_events = std::max(stats_.max_queue_events, queued_events_);
  wake_.notify_one();
  return true;
}

void RecordingWriter::fail(const std::string& what) {
  const std::lock_guard lock(mutex_);
  if (stats_.error.empty()) stats_.error = what + ": " + std::strerror(errno);
  failed_ = true;
  room_.notify_all();
}

void RecordingWriter::write_chunk(ChunkType type, Tick first_tick, Tick last_tick, std::uint32_t count,
                                  const std::vector<std::uint8_t>& raw) {
  if (failed_) return;
  compressor_.compress(raw, options_.zstd_level, stored_);
  const std::vector<std::uint8_t>& stored = stored_;
  ChunkHeader h;
  h.type = type;
  h.codec = Codec::zstd;
  h.sequence = sequence_++;
  h.first_tick = first_tick;
  h.last_tick = last_tick;
  h.count = count;
  h.raw_size = static_cast<std::uint32_t>(raw.size());
  h.stored_size = static_cast<std::uint32_t>(stored.size());
  h.payload_hash = hash64(stored);
  auto head = pack_header(h);
  if (type == ChunkType::events) index_.push_back(IndexEntry{file_bytes_, first_tick, last_tick, count});
  const bool index_full = type == ChunkType::events && index_.size() >= std::max<std::size_t>(options_.index_entries_per_chunk, 1);
  if (type == ChunkType::turnarounds) table_index_.push_back(IndexEntry{file_bytes_, first_tick, last_tick, count});
  const bool table_index_full = type == ChunkType::turnarounds &&
                                table_index_.size() >= std::max<std::size_t>(options_.table_index_entries_per_chunk, 1);
  const std::uint64_t chunk_at = file_bytes_;
  if (!write_all(fd_, {iovec{head.data(), head.size()},
                       iovec{const_cast<std::uint8_t*>(stored.data()), stored.size()}})) {
    fail("writing '" + file_path_ + "'");
    return;
  }
  if (options_.fsync == FsyncPolicy::chunk && ::fdatasync(fd_) != 0) fail("syncing '" + file_path_ + "'");
  file_bytes_ += head.size() + stored.size();
  if (type == ChunkType::events) {
    file_events_written_ += count;
    if (!file_has_events_) file_first_tick_ = first_tick;
    file_has_events_ = true;
  }
  {
    const std::lock_guard lock(mutex_);
    ++stats_.chunks;
    stats_.bytes += head.size() + stored.size();
    if (type == ChunkType::events) stats_.events_written += count;
    if (type == ChunkType::turnarounds) stats_.results_written += count;
  }
  if (type == ChunkType::table_index) last_table_index_at_ = chunk_at;
  // A long file's index goes out in parts, so the writer holds at most one part of it.
  if (index_full) write_index();
  if (table_index_full) write_table_index();
}

void RecordingWriter::cut_chunk() {
  std::vector<std::uint8_t> raw;
  if (!pending_events_.empty()) {
    const Tick first = pending_events_.front().tick;
    encode_events(pending_events_, first, raw);
    write_chunk(ChunkType::events, first, pending_events_.back().tick,
                static_cast<std::uint32_t>(pending_events_.size()), raw);
    pending_events_.clear();
  }
  if (!pending_turns_.empty()) {
    raw.clear();
    encode_turnarounds(pending_turns_, raw);
    write_chunk(ChunkType::truth_turnarounds, 0, 0, static_cast<std::uint32_t>(pending_turns_.size()), raw);
    pending_turns_.clear();
  }
  if (!pending_errors_.empty()) {
    raw.clear();
    encode_error_samples(pending_errors_, raw);
    write_chunk(ChunkType::truth_errors, 0, 0, static_cast<std::uint32_t>(pending_errors_.size()), raw);
    pending_errors_.clear();
  }
}

void RecordingWriter::cut_results() {
  if (pending_results_.empty()) return;
  std::vector<std::uint8_t> raw;
  encode_results(pending_results_, raw);
  // The header's ticks span the rows' times (rows come gyro by gyro within a block, so the
  // first and last are not the earliest and latest): a reader picks chunks by them.
  double earliest_s = pending_results_.front().time_s;
  double latest_s = earliest_s;
  for (const TurnaroundRecord& r : pending_results_) {
    earliest_s = std::min(earliest_s, r.time_s);
    latest_s = std::max(latest_s, r.time_s);
  }
  const auto tick = [this](double t_s) { return static_cast<Tick>(std::max(t_s, 0.0) * clock_.rate_hz); };
  write_chunk(ChunkType::turnarounds, tick(earliest_s), tick(latest_s) + 1,
              static_cast<std::uint32_t>(pending_results_.size()), raw);
  pending_results_.clear();
}

void RecordingWriter::absorb(Item& item) {
  if (!item.results.empty()) {
    pending_results_.insert(pending_results_.end(), item.results.begin(), item.results.end());
    if (pending_results_.size() >= options_.max_chunk_events ||
        pending_results_.back().time_s - pending_results_.front().time_s >= options_.results_interval_s) {
      cut_results();
    }
    return;
  }
  if (item.drop_marker) {
    cut_chunk();  // keep the file in stream order
    std::vector<std::uint8_t> raw;
    encode_gaps(std::vector{StreamGap{item.drop_from, item.drop_to}}, raw);
    write_chunk(ChunkType::drop, item.drop_from, item.drop_to, 1, raw);
    file_events_dropped_ += item.dropped;
    return;
  }
  EventBlock& b = item.block;
  // Gaps split the events around them so the file keeps the stream's order.
  std::size_t next_event = 0;
  for (const StreamGap& g : b.gaps) {
    while (next_event < b.events.size() && b.events[next_event].tick < g.to_tick) {
      pending_events_.push_back(b.events[next_event++]);
    }
    cut_chunk();
    std::vector<std::uint8_t> raw;
    encode_gaps(std::vector{g}, raw);
    write_chunk(ChunkType::gap, g.from_tick, g.to_tick, 1, raw);
  }
  pending_events_.insert(pending_events_.end(), b.events.begin() + static_cast<std::ptrdiff_t>(next_event),
                         b.events.end());
  pending_turns_.insert(pending_turns_.end(), b.turnarounds.begin(), b.turnarounds.end());
  pending_errors_.insert(pending_errors_.end(), b.error_samples.begin(), b.error_samples.end());
  const auto interval_ticks = static_cast<Tick>(options_.flush_interval_s * clock_.rate_hz);
  if (pending_events_.size() >= options_.max_chunk_events ||
      (!pending_events_.empty() && pending_events_.back().tick - pending_events_.front().tick >= interval_ticks)) {
    cut_chunk();
  }
}

void RecordingWriter::run() {
  for (;;) {
    Item item;
    bool drained = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return !queue_.empty() || closing_; });
      if (queue_.empty()) break;  // closing and drained
      item = std::move(queue_.front());
      queue_.pop_front();
      queued_events_ -= item.block.events.size() + item.results.size();
      backlog_since_trim_ = std::max(backlog_since_trim_, queued_events_ + item.block.events.size());
      drained = queued_events_ == 0;
    }
    room_.notify_all();
    absorb(item);
    maybe_rotate();
    if (drained && backlog_since_trim_ >= kTrimBacklog_events) {
      item = Item{};  // its copy of the block too
      ::malloc_trim(0);
      backlog_since_trim_ = 0;
    }
  }
  cut_chunk();
  cut_results();
  write_end_and_sync();
}

void RecordingWriter::write_index() {
  if (index_.empty()) return;
  std::vector<std::uint8_t> raw;
  encode_index(index_, raw);
  const auto entries = static_cast<std::uint32_t>(index_.size());
  index_.clear();
  write_chunk(ChunkType::index, 0, 0, entries, raw);
}

void RecordingWriter::write_table_index() {
  if (table_index_.empty()) return;
  std::vector<std::uint8_t> raw;
  encode_table_index(last_table_index_at_, table_index_, raw);
  const auto entries = static_cast<std::uint32_t>(table_index_.size());
  table_index_.clear();
  write_chunk(ChunkType::table_index, 0, 0, entries, raw);
}

void RecordingWriter::write_end_and_sync() {
  write_index();
  write_table_index();
  // The end chunk: this file's totals, so a reader knows it was closed, not cut short, and
  // where the table's index ends (a reader follows its parts back from there; kNoChunk: the
  // file has no table, so no part was written).
  const EndRecord end{file_events_written_, file_events_dropped_, last_table_index_at_};
  std::vector<std::uint8_t> raw;
  encode_end(end, raw);
  constexpr std::uint32_t kEndValues = 3;
  write_chunk(ChunkType::end, 0, 0, kEndValues, raw);
  if (options_.fsync != FsyncPolicy::never && !failed_ && ::fsync(fd_) != 0) fail("syncing '" + file_path_ + "'");
}

void RecordingWriter::maybe_rotate() {
  if (failed_) return;
  const bool by_size = options_.rotate_bytes > 0 && file_bytes_ >= options_.rotate_bytes;
  const bool by_time = options_.rotate_s > 0.0 && file_has_events_ && !pending_events_.empty() &&
                       static_cast<double>(pending_events_.back().tick - file_first_tick_) >=
                           options_.rotate_s * clock_.rate_hz;
  if (!by_size && !by_time) return;
  cut_chunk();
  cut_results();
  write_end_and_sync();
  if (::close(fd_) != 0) fail("closing '" + file_path_ + "'");
  fd_ = -1;
  unsigned part = 0;
  {
    const std::lock_guard lock(mutex_);
    part = stats_.files++;
  }
  try {
    open_file(part_path(path_, part));
  } catch (const std::runtime_error& e) {
    errno = EIO;
    fail(e.what());
  }
}

WriterStats RecordingWriter::close() {
  {
    const std::lock_guard lock(mutex_);
    if (closed_) return stats_;
    closing_ = true;
  }
  wake_.notify_one();
  room_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0 && ::close(fd_) != 0) fail("closing '" + file_path_ + "'");
  fd_ = -1;
  const std::lock_guard lock(mutex_);
  closed_ = true;
  return stats_;
}

WriterStats RecordingWriter::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace rlgc::rec
