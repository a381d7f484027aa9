// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/sigrok/sr_writer.hpp"

#include <libsigrokcxx/libsigrokcxx.hpp>

#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace sr = ::sigrok;  // libsigrok's C++ bindings; rlgc::sigrok is ours

namespace rlgc::sigrok {
namespace {

/// Samples per logic packet handed to the srzip output (libsigrok's own chunk size order).
constexpr std::size_t kPacketSamples = 1 << 20;
constexpr unsigned kBitsPerByte = 8;
constexpr std::size_t kMaxChannels = 64;

}  // namespace

struct SrzipWriter::Impl {
  std::string path;
  double rate_hz = 0.0;
  double clock_hz = 0.0;
  unsigned unit = 1;
  std::vector<int> bit_of;  // source channel -> bit (-1: not written)
  std::vector<bool> seen;   // per bit: an edge came (before it, the level is its opposite)
  std::uint64_t level = 0;
  std::uint64_t written = 0;       // samples handed to libsigrok
  std::vector<std::uint8_t> buffer;  // samples [written, written + buffered)
  std::size_t buffered = 0;
  std::uint64_t merged = 0;
  std::vector<std::uint64_t> last_sample;  // per bit: sample of its last edge
  bool finished = false;

  std::shared_ptr<sr::Context> ctx;
  std::shared_ptr<sr::UserDevice> device;
  std::shared_ptr<sr::Output> output;

  void put(std::uint64_t value) {
    std::memcpy(buffer.data() + buffered * unit, &value, unit);
    if (++buffered == kPacketSamples) flush();
  }
  void flush() {
    if (buffered == 0) return;
    output->receive(ctx->create_logic_packet(buffer.data(), buffered * unit, unit));
    written += buffered;
    buffered = 0;
  }
  /// Fills samples up to (not including) `sample` with the current level.
  void fill_to(std::uint64_t sample) {
    if (unit == 1) {  // runs of one byte: the common case, filled a packet at a time
      while (written + buffered < sample) {
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(sample - written - buffered, kPacketSamples - buffered));
        std::memset(buffer.data() + buffered, static_cast<int>(level & 0xFFU), n);
        buffered += n;
        if (buffered == kPacketSamples) flush();
      }
      return;
    }
    while (written + buffered < sample) put(level);
  }
};

SrzipWriter::SrzipWriter(const std::string& path, double samplerate_hz, double source_clock_hz,
                         const std::vector<SrWriterChannel>& channels)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  if (!(samplerate_hz > 0.0) || !std::isfinite(samplerate_hz)) {
    throw SigrokError(fmt::format("--sr-rate must be > 0 Hz (got {})", samplerate_hz));
  }
  if (channels.empty() || channels.size() > kMaxChannels) {
    throw SigrokError(fmt::format("a sigrok file holds 1 to {} channels (asked for {})", kMaxChannels, channels.size()));
  }
  s.path = path;
  s.rate_hz = std::round(samplerate_hz);
  s.clock_hz = source_clock_hz;
  s.unit = static_cast<unsigned>((channels.size() + kBitsPerByte - 1) / kBitsPerByte);
  if (s.unit > 2 && s.unit < 4) s.unit = 4;  // libsigrok's logic data comes in 1, 2, 4 or 8 bytes
  if (s.unit > 4) s.unit = 8;
  s.buffer.resize(kPacketSamples * s.unit);
  s.seen.assign(channels.size(), false);
  s.last_sample.assign(channels.size(), ~std::uint64_t{0});
  for (std::size_t b = 0; b < channels.size(); ++b) {
    const ChannelId c = channels[b].source_channel;
    if (c >= s.bit_of.size()) s.bit_of.resize(c + 1, -1);
    s.bit_of[c] = static_cast<int>(b);
  }
  try {
    s.ctx = sr::Context::create();
    s.ctx->set_log_level(sr::LogLevel::ERR);
    s.device = s.ctx->create_user_device("rlgc", "export", "1");
    for (std::size_t b = 0; b < channels.size(); ++b) {
      s.device->add_channel(static_cast<unsigned>(b), sr::ChannelType::LOGIC, channels[b].name);
    }
    const auto formats = s.ctx->output_formats();
    const auto srzip = formats.find("srzip");
    if (srzip == formats.end()) throw SigrokError("libsigrok has no srzip output");
    s.output = srzip->second->create_output(path, s.device);
    s.output->receive(s.ctx->create_header_packet(Glib::TimeVal(0, 0)));
    s.output->receive(s.ctx->create_meta_packet(
        {{sr::ConfigKey::SAMPLERATE, Glib::Variant<guint64>::create(static_cast<guint64>(s.rate_hz))}}));
  } catch (const sr::Error& e) {
    throw SigrokError(fmt::format("{}: cannot write a sigrok session file: {}", path, e.what()));
  }
}

SrzipWriter::~SrzipWriter() {
  if (!impl_->finished) {
    try {
      finish(0);
    } catch (const std::exception&) {  // a destructor cannot report; finish() is how errors are seen
    }
  }
}

void SrzipWriter::add(const std::vector<CrossingEvent>& events) {
  Impl& s = *impl_;
  const double samples_per_tick = s.rate_hz / s.clock_hz;
  for (const CrossingEvent& e : events) {
    if (e.channel >= s.bit_of.size() || s.bit_of[e.channel] < 0) continue;
    const auto bit = static_cast<unsigned>(s.bit_of[e.channel]);
    const auto sample = static_cast<std::uint64_t>(std::ceil(static_cast<double>(e.tick) * samples_per_tick));
    const std::uint64_t mask = std::uint64_t{1} << bit;
    if (!s.seen[bit]) {
      // Before its first edge a channel was at the other level: rewrite what is still buffered
      // (a channel silent for more than a packet starts low).
      s.seen[bit] = true;
      if (e.edge == Edge::falling && s.written == 0) {
        s.level |= mask;
        for (std::size_t i = 0; i < s.buffered; ++i) s.buffer[i * s.unit + bit / kBitsPerByte] |= static_cast<std::uint8_t>(1U << (bit % kBitsPerByte));
      }
    }
    if (sample < s.written + s.buffered) {
      ++s.merged;  // already written: the edge fell in a sample period another edge closed
    } else {
      s.fill_to(sample);
    }
    if (s.last_sample[bit] == sample) ++s.merged;
    s.last_sample[bit] = sample;
    if (e.edge == Edge::rising) {
      s.level |= mask;
    } else {
      s.level &= ~mask;
    }
  }
}

void SrzipWriter::finish(Tick end_tick) {
  Impl& s = *impl_;
  if (s.finished) return;
  s.finished = true;
  try {
    s.fill_to(static_cast<std::uint64_t>(std::ceil(static_cast<double>(end_tick) * s.rate_hz / s.clock_hz)) + 1);
    s.flush();
    s.output->receive(s.ctx->create_end_packet());
    s.output.reset();  // srzip writes its metadata and closes the zip here
  } catch (const sr::Error& e) {
    throw SigrokError(fmt::format("{}: writing the sigrok session file failed: {}", s.path, e.what()));
  }
}

std::uint64_t SrzipWriter::samples() const { return impl_->written + impl_->buffered; }
std::uint64_t SrzipWriter::merged_edges() const { return impl_->merged; }

}  // namespace rlgc::sigrok
