// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/phase_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace rlgc {

namespace {

/// Every store's bounds check: [first, first + count) within its `size` samples.
void check_range(std::size_t first, std::size_t count, std::size_t size) {
  if (first > size || count > size - first) throw std::out_of_range("phase store: read past its end");
}

}  // namespace

std::span<const double> MemoryPhaseStore::view(std::size_t first, std::size_t count,
                                               std::vector<double>& /*scratch*/) const {
  check_range(first, count, x_.size());
  return {x_.data() + first, count};
}

void SpanPhaseStore::append(double /*x*/) { throw std::logic_error("a span phase store is read-only"); }
void SpanPhaseStore::clear() { throw std::logic_error("a span phase store is read-only"); }

std::span<const double> SpanPhaseStore::view(std::size_t first, std::size_t count,
                                             std::vector<double>& /*scratch*/) const {
  check_range(first, count, x_.size());
  return x_.subspan(first, count);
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

namespace {

/// All of `bytes` at `offset` through pread or pwrite (short transfers and EINTR retried);
/// throws naming the file's directory and the reason (`eof_errno` when the file ends early).
template <typename Io, typename Buffer>
void transfer_all(Io io, int fd, Buffer* p, std::size_t bytes, off_t offset, const char* verb,
                  const std::string& directory, int eof_errno) {
  while (bytes > 0) {
    const ssize_t n = io(fd, p, bytes, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw std::runtime_error(std::string(verb) + " the whole-session Allan spill file in '" + directory +
                               "' failed: " + std::strerror(n < 0 ? errno : eof_errno));
    }
    p += n;
    bytes -= static_cast<std::size_t>(n);
    offset += n;
  }
}

}  // namespace

void FilePhaseStore::flush_tail() {
  transfer_all(::pwrite, fd_, reinterpret_cast<const char*>(tail_.data()), tail_.size() * sizeof(double),
               static_cast<off_t>(flushed_ * sizeof(double)), "writing", directory_, ENOSPC);
  flushed_ += tail_.size();
  tail_.clear();
}

std::span<const double> FilePhaseStore::view(std::size_t first, std::size_t count,
                                             std::vector<double>& scratch) const {
  check_range(first, count, size());
  if (first >= flushed_) return {tail_.data() + (first - flushed_), count};
  scratch.resize(count);
  // The part in the file, then any part still in the tail.
  const std::size_t from_file = std::min(count, flushed_ - first);
  transfer_all(::pread, fd_, reinterpret_cast<char*>(scratch.data()), from_file * sizeof(double),
               static_cast<off_t>(first * sizeof(double)), "reading", directory_, EIO);
  std::copy_n(tail_.begin(), count - from_file, scratch.begin() + static_cast<std::ptrdiff_t>(from_file));
  return {scratch.data(), count};
}

}  // namespace rlgc
