// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/event_export.hpp"

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "rlgc/daq/sigrok/sr_writer.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

/// The CSV is written in batches of this many bytes: one write per batch, not per row.
constexpr std::size_t kFlushBytes = 1 << 20;

std::string_view role_name(SignalRole r) { return r == SignalRole::a ? "A" : r == SignalRole::b ? "B" : "P"; }

}  // namespace

EventsCsvExport::EventsCsvExport(const std::string& path) : path_(path), out_(path, std::ios::trunc) {
  if (!out_) {
    throw SessionError(ErrorKind::config, fmt::format("events: cannot write '{}': {}", path, std::strerror(errno)), "events");
  }
}

void EventsCsvExport::on_start(const SessionStart& start) {
  clock_hz_ = start.clock_hz;
  channels_ = start.channels;
  out_ << "tick,time_s,channel,gyro,signal,edge\n";
}

void EventsCsvExport::on_block(const EventBlock& block) {
  for (const CrossingEvent& e : block.events) {
    const auto route = channels_.route(e.channel);
    fmt::format_to(std::back_inserter(buffer_), "{},{:.12g},{},{},{},{}\n", e.tick, static_cast<double>(e.tick) / clock_hz_,
                   e.channel, route ? fmt::format("{}", route->gyro) : std::string(),
                   route ? role_name(route->role) : std::string_view(), e.edge == Edge::rising ? "rising" : "falling");
    ++rows_;
  }
  if (buffer_.size() >= kFlushBytes) {
    out_ << buffer_;
    buffer_.clear();
  }
}

void EventsCsvExport::on_end(const SessionSummary&) {
  out_ << buffer_;
  buffer_.clear();
  out_.flush();
  if (!out_) throw SessionError(ErrorKind::io, fmt::format("events: writing '{}' failed", path_));
}

SigrokExport::SigrokExport(std::string path, double samplerate_hz) : path_(std::move(path)), samplerate_hz_(samplerate_hz) {
  if (!(samplerate_hz_ > 0.0)) {
    throw SessionError(ErrorKind::config, fmt::format("sr-rate must be > 0 Hz (got {})", samplerate_hz_), "sr-rate");
  }
}

SigrokExport::~SigrokExport() = default;

void SigrokExport::on_start(const SessionStart& start) {
  std::vector<sigrok::SrWriterChannel> channels;
  for (std::size_t g = 0; g < start.channels.gyro_count(); ++g) {
    const GyroChannels& c = start.channels.gyros()[g];
    channels.push_back({c.a, fmt::format("{}.A", g)});
    channels.push_back({c.b, fmt::format("{}.B", g)});
    if (c.pickoff) channels.push_back({*c.pickoff, fmt::format("{}.P", g)});
  }
  channels_ = channels.size();
  try {
    writer_ = std::make_unique<sigrok::SrzipWriter>(path_, samplerate_hz_, start.clock_hz, channels);
  } catch (const sigrok::SigrokError& e) {
    throw SessionError(ErrorKind::config, e.what(), "sr");
  }
}

void SigrokExport::on_block(const EventBlock& block) {
  if (!writer_) return;
  writer_->add(block.events);
  end_tick_ = block.complete_until_tick;
}

void SigrokExport::on_end(const SessionSummary&) {
  if (!writer_) return;
  try {
    writer_->finish(end_tick_);
  } catch (const sigrok::SigrokError& e) {
    throw SessionError(ErrorKind::io, e.what());
  }
}

std::uint64_t SigrokExport::samples() const { return writer_ ? writer_->samples() : 0; }
std::uint64_t SigrokExport::merged_edges() const { return writer_ ? writer_->merged_edges() : 0; }

}  // namespace rlgc::session
