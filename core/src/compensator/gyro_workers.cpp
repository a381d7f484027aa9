// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/gyro_workers.hpp"

namespace rlgc {

GyroWorkers::GyroWorkers(unsigned threads) {
  for (unsigned i = 1; i < threads; ++i) helpers_.emplace_back([this] { helper_loop(); });
}

GyroWorkers::~GyroWorkers() {
  {
    const std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : helpers_) t.join();
}

void GyroWorkers::run(std::size_t jobs, const std::function<void(std::size_t)>& job) {
  if (helpers_.empty() || jobs <= 1) {
    for (std::size_t i = 0; i < jobs; ++i) job(i);
    return;
  }
  {
    const std::lock_guard lock(mutex_);
    job_ = &job;
    jobs_ = jobs;
    next_ = 0;
    running_ = 0;
    error_ = nullptr;
    ++round_;
  }
  wake_.notify_all();
  work();
  std::unique_lock lock(mutex_);
  done_.wait(lock, [this] { return next_ >= jobs_ && running_ == 0; });
  job_ = nullptr;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void GyroWorkers::work() {
  std::unique_lock lock(mutex_);
  while (job_ != nullptr && next_ < jobs_) {
    const std::size_t i = next_++;
    ++running_;
    const std::function<void(std::size_t)>& job = *job_;
    lock.unlock();
    std::exception_ptr failed;
    try {
      job(i);
    } catch (...) {
      failed = std::current_exception();
    }
    lock.lock();
    if (failed && !error_) error_ = failed;
    --running_;
  }
  if (next_ >= jobs_ && running_ == 0) done_.notify_all();
}

void GyroWorkers::helper_loop() {
  std::size_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return quit_ || round_ != seen; });
      if (quit_) return;
      seen = round_;
    }
    work();
  }
}

}  // namespace rlgc
