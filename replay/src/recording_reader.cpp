// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/recording_reader.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include "rlgc/replay/chunk_codec.hpp"

namespace rlgc::rec {
namespace {
/// A header longer than this is not a header.
constexpr std::uint32_t kMaxHeaderJson = 16U << 20U;
}  // namespace

detail::Fd::~Fd() {
  if (fd_ >= 0) ::close(fd_);
}

detail::Fd& detail::Fd::operator=(Fd&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

std::size_t RecordingReader::read_up_to(void* into, std::size_t n, std::uint64_t offset) const {
  auto* p = static_cast<char*>(into);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd_.get(), p + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // the end of the file, or an I/O error
    done += static_cast<std::size_t>(got);
  }
  return done;
}

bool RecordingReader::read_at(void* into, std::size_t n, std::uint64_t offset) const {
  return read_up_to(into, n, offset) == n;
}

RecordingReader::RecordingReader(const std::string& path) : path_(path) {
  std::error_code ec;
  file_size_ = std::filesystem::file_size(path, ec);
  if (ec) throw RecordingError(fmt::format("{}: cannot read: {}", path, ec.message()));
  fd_ = detail::Fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd_.get() < 0) throw RecordingError(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  std::array<std::uint8_t, 16> fixed{};
  const std::size_t got = read_up_to(fixed.data(), fixed.size(), 0);
  if (got < kFileMagic.size() || std::memcmp(fixed.data(), kFileMagic.data(), kFileMagic.size()) != 0) {
    throw RecordingError(fmt::format("{}: not an rlgc recording (no recording signature)", path));
  }
  if (got < fixed.size()) throw RecordingError(fmt::format("{}: truncated header ({} bytes)", path, file_size_));
  const std::uint16_t version = static_cast<std::uint16_t>(fixed[8] | (fixed[9] << 8U));
  if (version > kFormatVersion) {
    throw RecordingError(fmt::format("{}: recording format version {} is newer than this rlgc reads ({}); "
                                     "update rlgc", path, version, kFormatVersion));
  }
  if (version == 0) throw RecordingError(fmt::format("{}: corrupt header (format version 0)", path));
  std::uint32_t len = 0;
  for (int i = 0; i < 4; ++i) len |= static_cast<std::uint32_t>(fixed[12 + static_cast<std::size_t>(i)]) << (8 * i);
  if (len > kMaxHeaderJson || 16ULL + len + 8 > file_size_) {
    throw RecordingError(fmt::format("{}: truncated header (needs {} bytes, file has {})", path,
                                     16ULL + len + 8, file_size_));
  }
  std::vector<std::uint8_t> head(fixed.begin() + 8, fixed.end());
  head.resize(8 + len);
  std::array<std::uint8_t, 8> hb{};
  const bool read = read_at(head.data() + 8, len, 16) && read_at(hb.data(), hb.size(), 16ULL + len);
  std::uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h |= static_cast<std::uint64_t>(hb[static_cast<std::size_t>(i)]) << (8 * i);
  if (!read || h != hash64(head)) throw RecordingError(fmt::format("{}: corrupt header (checksum mismatch)", path));
  try {
    raw_metadata_ = nlohmann::json::parse(head.begin() + 8, head.end());
  } catch (const nlohmann::json::exception&) {
    throw RecordingError(fmt::format("{}: corrupt header (metadata is not JSON)", path));
  }
  try {
    metadata_ = RecordingMetadata::from_json(raw_metadata_);
  } catch (const std::exception& e) {
    throw RecordingError(fmt::format("{}: {}", path, e.what()));
  }
  pos_ = 16ULL + len + 8;
  first_chunk_at_ = pos_;
}

bool RecordingReader::resync() {
  // Scan forward for the next chunk magic whose header checks out.
  std::vector<char> buf(1U << 16U);
  std::uint64_t from = pos_ + 1;
  while (from + kChunkHeaderSize <= file_size_) {
    const std::size_t n = read_up_to(buf.data(), buf.size(), from);
    for (std::size_t i = 0; i + kChunkMagic.size() <= n; ++i) {
      if (std::memcmp(&buf[i], kChunkMagic.data(), kChunkMagic.size()) != 0) continue;
      const std::uint64_t at = from + i;
      if (at + kChunkHeaderSize > file_size_) return false;
      std::array<std::uint8_t, kChunkHeaderSize> hb{};
      ChunkHeader h;
      if (read_at(hb.data(), hb.size(), at) && unpack_header(hb, h)) {
        diag_.problems.push_back(fmt::format("resynchronised at byte {}", at));
        pos_ = at;
        return true;
      }
    }
    if (n < kChunkMagic.size()) break;
    from += n - (kChunkMagic.size() - 1);
  }
  return false;
}

std::optional<ChunkData> RecordingReader::next() {
  ChunkData c;
  if (!next(c)) return std::nullopt;
  return c;
}

bool RecordingReader::next(ChunkData& c) { return next(c, nullptr); }

void RecordingReader::clear(ChunkData& c) const {
  c.index.clear();
  c.events.clear();
  c.gaps.clear();
  c.turnarounds.clear();
  c.error_samples.clear();
  c.results.clear();
  c.previous_part = kNoChunk;
  c.end = EndRecord{};
}

bool RecordingReader::load(const ChunkHeader& h, std::uint64_t offset, ChunkData& c) {
  const std::uint64_t payload_at = offset + kChunkHeaderSize;
  stored_.resize(h.stored_size);
  const bool payload_read = read_at(stored_.data(), stored_.size(), payload_at);
  c.header = h;
  c.offset = offset;
  bool ok = payload_read && hash64(stored_) == h.payload_hash;
  if (ok) ok = h.codec == Codec::zstd ? decompressor_.decompress(stored_, h.raw_size, raw_) : (raw_ = stored_, true);
  const std::vector<std::uint8_t>& raw = raw_;
  // (A count the payload cannot hold is damage, found by the decoder: not reserved for.)
  if (ok && h.type == ChunkType::events && h.count <= raw.size()) c.events.reserve(h.count);
  if (ok) {
    switch (h.type) {
      case ChunkType::events: ok = decode_events(raw, h.first_tick, h.count, c.events); break;
      case ChunkType::gap:
      case ChunkType::drop: ok = decode_gaps(raw, h.count, c.gaps); break;
      case ChunkType::truth_turnarounds: ok = decode_turnarounds(raw, h.count, c.turnarounds); break;
      case ChunkType::truth_errors: ok = decode_error_samples(raw, h.count, c.error_samples); break;
      case ChunkType::index: ok = decode_index(raw, h.count, c.index); break;
      case ChunkType::turnarounds: ok = decode_results(raw, h.count, c.results); break;
      case ChunkType::table_index: ok = decode_table_index(raw, h.count, c.previous_part, c.index); break;
      case ChunkType::end: ok = decode_end(raw, h.count, c.end); break;
      default: diag_.problems.push_back(fmt::format("chunk {} at byte {}: unknown type {}, skipped",
                                                    h.sequence, offset, static_cast<int>(h.type)));
    }
  }
  if (!ok) {
    ++diag_.chunks_bad;
    diag_.problems.push_back(fmt::format("chunk {} at byte {}: checksum or payload damaged, skipped",
                                         h.sequence, offset));
    clear(c);
    return false;
  }
  ++diag_.chunks_ok;
  return true;
}

bool RecordingReader::next(ChunkData& c, const ChunkFilter& wanted) {
  clear(c);
  while (!done_) {
    if (pos_ == file_size_) {
      done_ = true;
      diag_.end_offset = pos_;
      diag_.end_reason = diag_.clean_end ? "closed cleanly" : "ends after a complete chunk without an end "
                                                              "chunk (the writer did not close the file)";
      return false;
    }
    if (pos_ + kChunkHeaderSize > file_size_) {
      done_ = true;
      diag_.end_offset = pos_;
      diag_.end_reason = fmt::format("cut short at byte {} inside a chunk header (writer killed or disk full)", pos_);
      return false;
    }
    ChunkHeader h;
    if (!read_header_at(pos_, h)) {
      ++diag_.chunks_bad;
      diag_.problems.push_back(fmt::format("bad chunk header at byte {}: skipped", pos_));
      if (!resync()) {
        done_ = true;
        diag_.end_offset = pos_;
        diag_.end_reason = fmt::format("no readable chunk after byte {}", pos_);
        return false;
      }
      continue;
    }
    const std::uint64_t at = pos_;
    const std::uint64_t payload_at = at + kChunkHeaderSize;
    if (wanted && h.type != ChunkType::end && !wanted(h) && payload_at + h.stored_size <= file_size_) {
      // Not wanted: its payload is neither read nor checked (the end chunk always is: it
      // says how the file ends).
      ++diag_.chunks_skipped;
      pos_ = payload_at + h.stored_size;
      continue;
    }
    if (payload_at + h.stored_size > file_size_) {
      done_ = true;
      diag_.end_offset = pos_;
      diag_.end_reason = fmt::format("cut short at byte {} inside chunk {} (writer killed or disk full); "
                                     "everything before it is intact", pos_, h.sequence);
      return false;
    }
    pos_ = payload_at + h.stored_size;
    if (!load(h, at, c)) continue;
    if (h.type == ChunkType::end) diag_.clean_end = true;
    return true;
  }
  return false;
}

bool RecordingReader::read_header_at(std::uint64_t offset, ChunkHeader& h) const {
  std::array<std::uint8_t, kChunkHeaderSize> hb{};
  return offset >= first_chunk_at_ && offset + kChunkHeaderSize <= file_size_ && read_at(hb.data(), hb.size(), offset) &&
         unpack_header(hb, h) && h.stored_size <= kMaxPayload && h.raw_size <= kMaxPayload;
}

bool RecordingReader::no_chunk_at(std::uint64_t offset, ChunkData& c) {
  clear(c);
  ++diag_.chunks_bad;
  diag_.problems.push_back(fmt::format("no readable chunk at byte {}", offset));
  return false;
}

bool RecordingReader::read_chunk_at(std::uint64_t offset, ChunkData& c) {
  ChunkHeader h;
  if (!read_header_at(offset, h)) return no_chunk_at(offset, c);
  return read_chunk_at(offset, h, c);
}

bool RecordingReader::read_chunk_at(std::uint64_t offset, const ChunkHeader& h, ChunkData& c) {
  if (offset + kChunkHeaderSize + h.stored_size > file_size_) return no_chunk_at(offset, c);
  clear(c);
  return load(h, offset, c);
}

std::uint64_t RecordingReader::find_end_chunk() const {
  // The end chunk is the last one: a 60-byte header and a few dozen bytes of payload. Search
  // the file's tail backwards for a header that checks out and ends exactly at the end.
  constexpr std::uint64_t kTail = 4096;
  if (file_size_ < first_chunk_at_ + kChunkHeaderSize) return kNoChunk;
  const std::uint64_t from = std::max(first_chunk_at_, file_size_ - std::min(file_size_, kTail));
  std::vector<std::uint8_t> tail(file_size_ - from);
  if (!read_at(tail.data(), tail.size(), from)) return kNoChunk;
  for (std::size_t i = tail.size() - kChunkHeaderSize + 1; i-- > 0;) {
    if (std::memcmp(&tail[i], kChunkMagic.data(), kChunkMagic.size()) != 0) continue;
    ChunkHeader h;
    if (!unpack_header(std::span<const std::uint8_t, kChunkHeaderSize>(&tail[i], kChunkHeaderSize), h)) continue;
    if (h.type == ChunkType::end && from + i + kChunkHeaderSize + h.stored_size == file_size_) return from + i;
  }
  return kNoChunk;
}

std::optional<std::vector<IndexEntry>> RecordingReader::table_index(std::string& why) {
  const std::uint64_t end_at = find_end_chunk();
  if (end_at == kNoChunk) {
    why = "the file does not end with an end chunk (its writer did not close it)";
    return std::nullopt;
  }
  ChunkData c;
  if (!read_chunk_at(end_at, c)) {
    why = fmt::format("its end chunk at byte {} is damaged", end_at);
    return std::nullopt;
  }
  if (!c.end.table_index_offset) {
    why = "written by an rlgc that kept no turnaround-table index";
    return std::nullopt;
  }
  std::vector<std::vector<IndexEntry>> parts;
  std::uint64_t at = *c.end.table_index_offset;
  std::uint64_t below = end_at;  // parts go backwards through the file: anything else is a loop
  while (at != kNoChunk) {
    if (at >= below || !read_chunk_at(at, c) || c.header.type != ChunkType::table_index) {
      why = fmt::format("its turnaround-table index is damaged (no index part at byte {})", at);
      return std::nullopt;
    }
    parts.push_back(std::move(c.index));
    below = at;
    at = c.previous_part;
  }
  std::vector<IndexEntry> entries;
  for (auto part = parts.rbegin(); part != parts.rend(); ++part) entries.insert(entries.end(), part->begin(), part->end());
  return entries;
}

}  // namespace rlgc::rec
