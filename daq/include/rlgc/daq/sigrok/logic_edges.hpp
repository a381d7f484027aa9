// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Sampled logic -> the edge events a counter card delivers. A logic analyzer samples every
// channel at once (unitsize bytes per sample, channel k in bit k); every level change of a
// mapped channel is an edge at tick = sample index, with its polarity, so the decoder and
// compensator downstream cannot tell an analyzer from a time-to-digital card.
//
// Speed matters: a 24 MHz capture is 24 M samples/s, and a gyro's comparators change on only
// a few percent of them. Whole 64-bit words of samples are compared with their one-sample
// shift, so a run of unchanged samples costs a load and a compare per word.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "rlgc/core/event.hpp"

namespace rlgc::sigrok {

/// The widest sample the extractor takes: 64 channels.
inline constexpr unsigned kMaxUnitSize = 8;

class LogicEdgeExtractor {
 public:
  /// `channels`: the bit index of every mapped channel (each < 8·unit_size); an edge on bit
  /// k is reported as ChannelId k. Throws std::invalid_argument on a bad unit size or bit.
  LogicEdgeExtractor(const std::vector<unsigned>& channels, unsigned unit_size);

  /// Appends every edge in `data` (whole samples; a trailing part-sample waits for the next
  /// call). The first sample of a stream only sets the levels: an edge needs a level before it.
  void feed(std::span<const std::uint8_t> data, std::vector<CrossingEvent>& out);

  /// Samples seen so far (the next sample's tick).
  [[nodiscard]] std::uint64_t samples() const { return sample_; }
  /// Skip `n` samples that were lost: the next sample only sets the levels again.
  void skip(std::uint64_t n);
  [[nodiscard]] unsigned unit_size() const { return unit_; }

 private:
  void feed_packed(const std::uint8_t* p, std::size_t samples, std::vector<CrossingEvent>& out);
  void feed_generic(const std::uint8_t* p, std::size_t samples, std::vector<CrossingEvent>& out);
  void emit(std::uint64_t changed, std::uint64_t now, std::uint64_t tick, std::vector<CrossingEvent>& out) const;

  std::uint64_t mask_ = 0;
  unsigned unit_ = 1;
  std::uint64_t previous_ = 0;
  bool have_previous_ = false;
  std::uint64_t sample_ = 0;
  std::array<std::uint8_t, kMaxUnitSize> partial_{};
  unsigned partial_bytes_ = 0;
};

}  // namespace rlgc::sigrok
