// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/sigrok/logic_edges.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

namespace rlgc::sigrok {
namespace {

constexpr unsigned kBitsPerByte = 8;
constexpr std::size_t kWordBytes = sizeof(std::uint64_t);

std::uint64_t load_sample(const std::uint8_t* p, unsigned unit) {
  std::uint64_t v = 0;
  std::memcpy(&v, p, unit);  // little-endian host, as libsigrok's logic data
  return v;
}

std::uint64_t unit_mask(unsigned unit) {
  return unit == kWordBytes ? ~std::uint64_t{0} : (std::uint64_t{1} << (unit * kBitsPerByte)) - 1;
}

}  // namespace

static_assert(std::endian::native == std::endian::little, "logic samples are read as little-endian words");

LogicEdgeExtractor::LogicEdgeExtractor(const std::vector<unsigned>& channels, unsigned unit_size) : unit_(unit_size) {
  if (unit_size == 0 || unit_size > kMaxUnitSize) {
    throw std::invalid_argument("logic unit size must be 1 to " + std::to_string(kMaxUnitSize) + " bytes (got " +
                                std::to_string(unit_size) + ")");
  }
  for (const unsigned bit : channels) {
    if (bit >= unit_size * kBitsPerByte) {
      throw std::invalid_argument("channel " + std::to_string(bit) + " is not in a " + std::to_string(unit_size) +
                                  "-byte sample");
    }
    mask_ |= std::uint64_t{1} << bit;
  }
}

void LogicEdgeExtractor::skip(std::uint64_t n) {
  sample_ += n;
  have_previous_ = false;
  partial_bytes_ = 0;
}

void LogicEdgeExtractor::emit(std::uint64_t changed, std::uint64_t now, std::uint64_t tick,
                              std::vector<CrossingEvent>& out) const {
  while (changed != 0) {
    const int bit = std::countr_zero(changed);
    changed &= changed - 1;
    out.push_back(CrossingEvent{tick, static_cast<ChannelId>(bit),
                                ((now >> bit) & 1U) != 0 ? Edge::rising : Edge::falling});
  }
}

void LogicEdgeExtractor::feed(std::span<const std::uint8_t> data, std::vector<CrossingEvent>& out) {
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  if (partial_bytes_ > 0) {  // complete the sample the last call cut
    const std::size_t take = std::min<std::size_t>(unit_ - partial_bytes_, n);
    std::memcpy(partial_.data() + partial_bytes_, p, take);
    partial_bytes_ += static_cast<unsigned>(take);
    p += take;
    n -= take;
    if (partial_bytes_ < unit_) return;
    partial_bytes_ = 0;
    feed_generic(partial_.data(), 1, out);
  }
  const std::size_t samples = n / unit_;
  if (unit_ == 1 || unit_ == 2 || unit_ == 4) {
    feed_packed(p, samples, out);
  } else {
    feed_generic(p, samples, out);
  }
  const std::size_t rest = n - samples * unit_;
  std::memcpy(partial_.data(), p + samples * unit_, rest);
  partial_bytes_ = static_cast<unsigned>(rest);
}

void LogicEdgeExtractor::feed_generic(const std::uint8_t* p, std::size_t samples, std::vector<CrossingEvent>& out) {
  for (std::size_t i = 0; i < samples; ++i, p += unit_, ++sample_) {
    const std::uint64_t now = load_sample(p, unit_) & mask_;
    if (have_previous_ && now != previous_) emit(now ^ previous_, now, sample_, out);
    previous_ = now;
    have_previous_ = true;
  }
}

// Units of 1, 2 or 4 bytes pack evenly into a word: compare each word with itself shifted
// by one sample (the previous word's last sample shifted in), masked to the mapped bits.
void LogicEdgeExtractor::feed_packed(const std::uint8_t* p, std::size_t samples, std::vector<CrossingEvent>& out) {
  if (samples == 0) return;
  if (!have_previous_) {
    feed_generic(p, 1, out);
    p += unit_;
    --samples;
  }
  const unsigned shift = unit_ * kBitsPerByte;
  const std::size_t per_word = kWordBytes / unit_;
  std::uint64_t word_mask = 0;
  for (std::size_t k = 0; k < per_word; ++k) word_mask |= (mask_ & unit_mask(unit_)) << (k * shift);
  const std::size_t words = samples / per_word;
  for (std::size_t w = 0; w < words; ++w, p += kWordBytes) {
    std::uint64_t word = 0;
    std::memcpy(&word, p, kWordBytes);
    const std::uint64_t before = (word << shift) | previous_;
    const std::uint64_t changed = (word ^ before) & word_mask;
    if (changed != 0) {
      for (std::size_t k = 0; k < per_word; ++k) {
        const std::uint64_t c = (changed >> (k * shift)) & mask_;
        if (c != 0) emit(c, (word >> (k * shift)) & mask_, sample_ + k, out);
      }
    }
    previous_ = (word >> (kWordBytes * kBitsPerByte - shift)) & mask_;
    sample_ += per_word;
  }
  feed_generic(p, samples - words * per_word, out);
}

}  // namespace rlgc::sigrok
