// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/phase_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace rlgc {

std::span<const double> MemoryPhaseStore::view(std::size_t first, std::size_t count,
                                               std::vector<double>& /*scratch*/) const {
  if (first > x_.size() || count > x_.size() - first) throw std::out_of_range("phase store: read past its end");
  return {x_.data() + first, count};
}

FilePhaseStore::FilePhaseStore(const std::string& directory) : directory_(directory) {
  fd_ = ::open(directory.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd_ < 0) {
    // A file system without O_TMPFILE: a named file, unlinked at once.
    std::string path = directory + "/rlgc-phase-XXXXXX";
    fd_ = ::mkostemp(path.data(), O_CLOEXEC);
    if (fd_ >= 0) ::unlink(path.c_str());
  }
  if (fd_ < 0) {
    throw std::runtime_error("cannot create the whole-session Allan spill file in '" + directory +
                             "': " + std::strerror(errno));
  }
  tail_.reserve(kTailSamples);
}

FilePhaseStore::~FilePhaseStore() {
  if (fd_ >= 0) ::close(fd_);
}

void FilePhaseStore::append(double x) {
  tail_.push_back(x);
  if (tail_.size() == kTailSamples) flush_tail();
}

void FilePhaseStore::clear() {
  tail_.clear();
  flushed_ = 0;
  if (::ftruncate(fd_, 0) != 0) {
    throw std::runtime_error("cannot empty the whole-session Allan spill file in '" + directory_ + "': " + std::strerror(errno));
  }
}

void FilePhaseStore::flush_tail() {
  const auto* p = reinterpret_cast<const char*>(tail_.data());
  std::size_t left = tail_.size() * sizeof(double);
  auto offset = static_cast<off_t>(flushed_ * sizeof(double));
  while (left > 0) {
    const ssize_t n = ::pwrite(fd_, p, left, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw std::runtime_error("writing the whole-session Allan spill file in '" + directory_ +
                               "' failed: " + std::strerror(n < 0 ? errno : ENOSPC));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
    offset += n;
  }
  flushed_ += tail_.size();
  tail_.clear();
}

std::span<const double> FilePhaseStore::view(std::size_t first, std::size_t count,
                                             std::vector<double>& scratch) const {
  if (first > size() || count > size() - first) throw std::out_of_range("phase store: read past its end");
  if (first >= flushed_) return {tail_.data() + (first - flushed_), count};
  scratch.resize(count);
  // The part in the file, then any part still in the tail.
  const std::size_t from_file = std::min(count, flushed_ - first);
  auto* p = reinterpret_cast<char*>(scratch.data());
  std::size_t left = from_file * sizeof(double);
  auto offset = static_cast<off_t>(first * sizeof(double));
  while (left > 0) {
    const ssize_t n = ::pread(fd_, p, left, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw std::runtime_error("reading the whole-session Allan spill file in '" + directory_ +
                               "' failed: " + std::strerror(n < 0 ? errno : EIO));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
    offset += n;
  }
  std::copy_n(tail_.begin(), count - from_file, scratch.begin() + static_cast<std::ptrdiff_t>(from_file));
  return {scratch.data(), count};
}

}  // namespace rlgc
