// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/chunk_codec.hpp"

#include <cstring>
#include <stdexcept>

#include <xxhash.h>
#include <zstd.h>

#include "little_endian.hpp"

namespace rlgc::rec {
namespace {

constexpr unsigned kSymbolBits = 5;
constexpr std::uint64_t kChannelEscape = 15;

void put_varint(std::uint64_t v, std::vector<std::uint8_t>& out) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7U;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

bool get_varint(std::span<const std::uint8_t> in, std::size_t& pos, std::uint64_t& v) {
  v = 0;
  for (unsigned shift = 0; shift < 64; shift += 7) {
    if (pos >= in.size()) return false;
    const std::uint8_t b = in[pos++];
    v |= static_cast<std::uint64_t>(b & 0x7fU) << shift;
    if ((b & 0x80U) == 0) return true;
  }
  return false;
}

using le::get_f64;
using le::put_f64;
using le::put_u64;
// Fixed truth records: gyro u32, flags u32, then doubles.
constexpr std::size_t kTurnRecord = 4 + 4 + 6 * 8;
constexpr std::size_t kErrorRecord = 4 + 4 + 2 * 8;
// The turnaround table: gyro u32, flags u8, model health u8, u16 reserved, reversals u32,
// u32 reserved, then eight doubles (docs/recording-format.md).
constexpr std::size_t kResultRecord = 16 + 8 * 8;
constexpr std::uint8_t kResultMinimum = 1U;
constexpr std::uint8_t kResultEstimated = 2U;
constexpr std::uint8_t kResultLearning = 4U;

}  // namespace

void encode_events(std::span<const CrossingEvent> events, Tick first_tick, std::vector<std::uint8_t>& out) {
  Tick prev = first_tick;
  for (const CrossingEvent& e : events) {
    const std::uint64_t delta = e.tick - prev;
    prev = e.tick;
    const std::uint64_t ch = std::min<std::uint64_t>(e.channel, kChannelEscape);
    put_varint((delta << kSymbolBits) | (ch << 1U) | static_cast<std::uint64_t>(e.edge), out);
    if (ch == kChannelEscape) put_varint(e.channel, out);
  }
}

bool decode_events(std::span<const std::uint8_t> payload, Tick first_tick, std::uint32_t count,
                   std::vector<CrossingEvent>& out) {
  // Every event takes at least one byte: a count beyond that is damage (and must not size
  // anything). On a damaged payload the vector is cut back to what it held.
  if (count > payload.size()) return false;
  const std::size_t base = out.size();
  std::size_t pos = 0;
  Tick tick = first_tick;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::uint64_t v = 0;
    std::uint64_t ch = 0;
    if (!get_varint(payload, pos, v) || ((ch = (v >> 1U) & 0xfU) == kChannelEscape && !get_varint(payload, pos, ch)) ||
        ch > 0xffff) {
      out.resize(base);
      return false;
    }
    tick += v >> kSymbolBits;
    out.push_back(CrossingEvent{tick, static_cast<ChannelId>(ch), (v & 1U) != 0 ? Edge::rising : Edge::falling});
  }
  if (pos != payload.size()) {
    out.resize(base);
    return false;
  }
  return true;
}

void encode_gaps(std::span<const StreamGap> gaps, std::vector<std::uint8_t>& out) {
  for (const StreamGap& g : gaps) {
    put_u64(g.from_tick, out);
    put_u64(g.to_tick, out);
  }
}

bool decode_gaps(std::span<const std::uint8_t> p, std::uint32_t count, std::vector<StreamGap>& out) {
  if (p.size() != std::size_t{count} * 16) return false;
  for (std::uint32_t i = 0; i < count; ++i) {
    out.push_back(StreamGap{le::get<std::uint64_t>(&p[16 * i]), le::get<std::uint64_t>(&p[16 * i + 8])});
  }
  return true;
}

void encode_turnarounds(std::span<const TurnaroundTruth> ts, std::vector<std::uint8_t>& out) {
  for (const TurnaroundTruth& t : ts) {
    std::uint8_t head[8];
    le::put(static_cast<std::uint32_t>(t.gyro), head);
    le::put(static_cast<std::uint32_t>(t.phase_minimum ? 1 : 0), head + 4);
    out.insert(out.end(), head, head + 8);
    for (const double d : {t.time_s, t.vertex_phase_rad, t.curvature_rad_per_s2, t.true_step_rad,
                           t.fresnel_step_rad, 0.0}) {
      put_f64(d, out);
    }
  }
}

bool decode_turnarounds(std::span<const std::uint8_t> p, std::uint32_t count, std::vector<TurnaroundTruth>& out) {
  if (p.size() != std::size_t{count} * kTurnRecord) return false;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t* r = &p[kTurnRecord * i];
    TurnaroundTruth t;
    t.gyro = le::get<std::uint32_t>(r);
    t.phase_minimum = le::get<std::uint32_t>(r + 4) != 0;
    t.time_s = get_f64(r + 8);
    t.vertex_phase_rad = get_f64(r + 16);
    t.curvature_rad_per_s2 = get_f64(r + 24);
    t.true_step_rad = get_f64(r + 32);
    t.fresnel_step_rad = get_f64(r + 40);
    out.push_back(t);
  }
  return true;
}

void encode_results(std::span<const TurnaroundRecord> rs, std::vector<std::uint8_t>& out) {
  out.reserve(out.size() + rs.size() * kResultRecord);
  for (const TurnaroundRecord& t : rs) {
    std::uint8_t head[16];
    le::put(static_cast<std::uint32_t>(t.gyro), head);
    head[4] = static_cast<std::uint8_t>((t.phase_minimum ? kResultMinimum : 0U) | (t.estimated ? kResultEstimated : 0U) |
                                        (t.learning ? kResultLearning : 0U));
    head[5] = static_cast<std::uint8_t>(t.model_health);
    le::put(std::uint16_t{0}, head + 6);
    le::put(t.reversals, head + 8);
    le::put(std::uint32_t{0}, head + 12);
    out.insert(out.end(), head, head + 16);
    for (const double d : {t.time_s, t.vertex_phase_rad, t.curvature_rad_per_s2, t.fit_step_rad, t.fit_sigma_rad,
                           t.applied_step_rad, t.model_weight, t.known_at_s}) {
      put_f64(d, out);
    }
  }
}

bool decode_results(std::span<const std::uint8_t> p, std::uint32_t count, std::vector<TurnaroundRecord>& out) {
  if (p.size() != std::size_t{count} * kResultRecord) return false;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t* r = &p[kResultRecord * i];
    TurnaroundRecord t;
    t.gyro = le::get<std::uint32_t>(r);
    const std::uint8_t flags = r[4];
    if (r[5] > static_cast<std::uint8_t>(ModelHealth::fallback)) return false;
    t.phase_minimum = (flags & kResultMinimum) != 0;
    t.estimated = (flags & kResultEstimated) != 0;
    t.learning = (flags & kResultLearning) != 0;
    t.model_health = static_cast<ModelHealth>(r[5]);
    t.reversals = le::get<std::uint32_t>(r + 8);
    t.time_s = get_f64(r + 16);
    t.vertex_phase_rad = get_f64(r + 24);
    t.curvature_rad_per_s2 = get_f64(r + 32);
    t.fit_step_rad = get_f64(r + 40);
    t.fit_sigma_rad = get_f64(r + 48);
    t.applied_step_rad = get_f64(r + 56);
    t.model_weight = get_f64(r + 64);
    t.known_at_s = get_f64(r + 72);
    out.push_back(t);
  }
  return true;
}

void encode_error_samples(std::span<const ErrorSample> ss, std::vector<std::uint8_t>& out) {
  for (const ErrorSample& s : ss) {
    std::uint8_t head[8];
    le::put(static_cast<std::uint32_t>(s.gyro), head);
    le::put(std::uint32_t{0}, head + 4);
    out.insert(out.end(), head, head + 8);
    put_f64(s.time_s, out);
    put_f64(s.error_rad, out);
  }
}

bool decode_error_samples(std::span<const std::uint8_t> p, std::uint32_t count, std::vector<ErrorSample>& out) {
  if (p.size() != std::size_t{count} * kErrorRecord) return false;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t* r = &p[kErrorRecord * i];
    out.push_back(ErrorSample{le::get<std::uint32_t>(r), get_f64(r + 8), get_f64(r + 16)});
  }
  return true;
}

void encode_index(std::span<const IndexEntry> entries, std::vector<std::uint8_t>& out) {
  for (const IndexEntry& e : entries) {
    put_u64(e.offset, out);
    put_u64(e.first_tick, out);
    put_u64(e.last_tick, out);
    put_u64(e.count, out);  // u32 count + u32 reserved
  }
}

bool decode_index(std::span<const std::uint8_t> p, std::uint32_t count, std::vector<IndexEntry>& out) {
  constexpr std::size_t kEntry = 32;
  if (p.size() != std::size_t{count} * kEntry) return false;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t* r = &p[kEntry * i];
    out.push_back(IndexEntry{le::get<std::uint64_t>(r), le::get<std::uint64_t>(r + 8), le::get<std::uint64_t>(r + 16),
                             le::get<std::uint32_t>(r + 24)});
  }
  return true;
}

void encode_table_index(std::uint64_t previous_part, std::span<const IndexEntry> entries, std::vector<std::uint8_t>& out) {
  put_u64(previous_part, out);
  put_u64(0, out);  // reserved
  encode_index(entries, out);
}

bool decode_table_index(std::span<const std::uint8_t> p, std::uint32_t count, std::uint64_t& previous_part,
                        std::vector<IndexEntry>& out) {
  constexpr std::size_t kPrefix = 16;
  if (p.size() < kPrefix) return false;
  previous_part = le::get<std::uint64_t>(p.data());
  return decode_index(p.subspan(kPrefix), count, out);
}

void encode_end(const EndRecord& end, std::vector<std::uint8_t>& out) {
  put_u64(end.events_written, out);
  put_u64(end.events_dropped, out);
  if (end.table_index_offset) put_u64(*end.table_index_offset, out);
}

bool decode_end(std::span<const std::uint8_t> p, std::uint32_t count, EndRecord& out) {
  constexpr std::size_t kValue = 8;
  constexpr std::uint32_t kTotals = 2;
  if (count < kTotals || p.size() != std::size_t{count} * kValue) return false;
  out.events_written = le::get<std::uint64_t>(p.data());
  out.events_dropped = le::get<std::uint64_t>(p.data() + kValue);
  out.table_index_offset.reset();
  if (count > kTotals) out.table_index_offset = le::get<std::uint64_t>(p.data() + 2 * kValue);
  return true;
}

void ChunkCompressor::Free::operator()(ZSTD_CCtx_s* c) const { ZSTD_freeCCtx(c); }
void ChunkDecompressor::Free::operator()(ZSTD_DCtx_s* c) const { ZSTD_freeDCtx(c); }

ChunkCompressor::ChunkCompressor() : ctx_(ZSTD_createCCtx()) {
  if (!ctx_) throw std::runtime_error("zstd: cannot create a compression context (out of memory)");
}

void ChunkCompressor::compress(std::span<const std::uint8_t> raw, int level, std::vector<std::uint8_t>& out) {
  out.resize(ZSTD_compressBound(raw.size()));
  const std::size_t n = ZSTD_compressCCtx(ctx_.get(), out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n) != 0) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
}

ChunkDecompressor::ChunkDecompressor() : ctx_(ZSTD_createDCtx()) {
  if (!ctx_) throw std::runtime_error("zstd: cannot create a decompression context (out of memory)");
}

bool ChunkDecompressor::decompress(std::span<const std::uint8_t> stored, std::uint32_t raw_size,
                                   std::vector<std::uint8_t>& out) {
  out.resize(raw_size);
  const std::size_t n = ZSTD_decompressDCtx(ctx_.get(), out.data(), out.size(), stored.data(), stored.size());
  return ZSTD_isError(n) == 0 && n == raw_size;
}

std::uint64_t hash64(std::span<const std::uint8_t> bytes) { return XXH3_64bits(bytes.data(), bytes.size()); }

std::array<std::uint8_t, kChunkHeaderSize> pack_header(const ChunkHeader& h) {
  std::array<std::uint8_t, kChunkHeaderSize> b{};
  std::memcpy(b.data(), kChunkMagic.data(), 4);
  b[4] = static_cast<std::uint8_t>(h.type);
  b[5] = static_cast<std::uint8_t>(h.codec);
  le::put(h.sequence, &b[8]);
  le::put(h.first_tick, &b[16]);
  le::put(h.last_tick, &b[24]);
  le::put(h.count, &b[32]);
  le::put(h.raw_size, &b[36]);
  le::put(h.stored_size, &b[40]);
  le::put(h.payload_hash, &b[44]);
  le::put(hash64(std::span(b.data(), 52)), &b[52]);
  return b;
}

bool unpack_header(std::span<const std::uint8_t, kChunkHeaderSize> b, ChunkHeader& h) {
  if (std::memcmp(b.data(), kChunkMagic.data(), 4) != 0) return false;
  if (le::get<std::uint64_t>(&b[52]) != hash64(std::span(b.data(), 52))) return false;
  h.type = static_cast<ChunkType>(b[4]);
  h.codec = static_cast<Codec>(b[5]);
  h.sequence = le::get<std::uint64_t>(&b[8]);
  h.first_tick = le::get<std::uint64_t>(&b[16]);
  h.last_tick = le::get<std::uint64_t>(&b[24]);
  h.count = le::get<std::uint32_t>(&b[32]);
  h.raw_size = le::get<std::uint32_t>(&b[36]);
  h.stored_size = le::get<std::uint32_t>(&b[40]);
  h.payload_hash = le::get<std::uint64_t>(&b[44]);
  return true;
}

}  // namespace rlgc::rec
