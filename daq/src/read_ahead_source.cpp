// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/read_ahead_source.hpp"

#include <algorithm>
#include <utility>

namespace rlgc {

ReadAheadSource::ReadAheadSource(EventSource& inner, std::size_t depth_blocks)
    : inner_(inner), depth_(std::max<std::size_t>(depth_blocks, 1)), reader_([this](const std::stop_token& s) { run(s); }) {}

ReadAheadSource::~ReadAheadSource() { finish(); }

void ReadAheadSource::finish() {
  reader_.request_stop();
  changed_.notify_all();
  if (reader_.joinable()) reader_.join();
  const std::lock_guard lock(mutex_);
  ended_ = true;
}

void ReadAheadSource::run(const std::stop_token& stop) {
  for (;;) {
    EventBlock block;
    {
      std::unique_lock lock(mutex_);
      if (!changed_.wait(lock, stop, [&] { return ready_.size() < depth_; })) return;
      if (!spare_.empty()) {
        block = std::move(spare_.back());
        spare_.pop_back();
      }
    }
    bool more = false;
    std::exception_ptr error;
    try {
      more = inner_.read(block);
    } catch (...) {
      error = std::current_exception();
    }
    {
      const std::lock_guard lock(mutex_);
      if (more) {
        ready_.push_back(std::move(block));
      } else {
        ended_ = true;
        error_ = error;
      }
    }
    changed_.notify_all();
    if (!more) return;
  }
}

bool ReadAheadSource::read(EventBlock& block) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return !ready_.empty() || ended_; });
  if (ready_.empty()) {
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    return false;
  }
  // The caller's old block becomes a spare: its buffers are reused for a later read.
  spare_.push_back(std::move(block));
  block = std::move(ready_.front());
  ready_.pop_front();
  lock.unlock();
  changed_.notify_all();
  return true;
}

}  // namespace rlgc
