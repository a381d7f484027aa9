// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A small fork-join pool for the compensator's gyros: run(n, job) calls job(0 … n−1), each
// once, on the calling thread and the pool's helpers, and returns when all are done. The
// gyros of a card are independent, so a block's gyros run side by side; the helpers wait
// between blocks instead of being started per block (a block of a replay is ≈ 2 ms of
// compensator work per gyro).
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace rlgc {

class GyroWorkers {
 public:
  /// `threads` in all, the caller's included (1: run() is a plain loop).
  explicit GyroWorkers(unsigned threads);
  ~GyroWorkers();
  GyroWorkers(const GyroWorkers&) = delete;
  GyroWorkers& operator=(const GyroWorkers&) = delete;

  /// The first exception a job threw is rethrown here, after every job has ended.
  void run(std::size_t jobs, const std::function<void(std::size_t)>& job);
  [[nodiscard]] unsigned threads() const { return static_cast<unsigned>(helpers_.size()) + 1U; }

 private:
  void helper_loop();
  /// Claims and runs jobs of the current round until none is left.
  void work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t)>* job_ = nullptr;
  std::size_t jobs_ = 0;
  std::size_t next_ = 0;
  std::size_t running_ = 0;  ///< jobs claimed and not yet ended
  std::size_t round_ = 0;
  bool quit_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> helpers_;
};

}  // namespace rlgc
