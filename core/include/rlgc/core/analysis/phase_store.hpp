// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// An append-only series of phase samples, read back at any index: what an Allan deviation
// over a whole session needs (its second and third differences reach back 3·m samples, and
// m grows with the session). In memory for a series that fits, or in an unlinked file
// (8 bytes a sample, read with pread, so the page cache and not the process holds it): an
// 8-hour run of one gyro at 800 samples/s is 23 M samples, 184 MB on disk, ~1 MB in RAM.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace rlgc {

class PhaseStore {
 public:
  virtual ~PhaseStore() = default;
  virtual void append(double x) = 0;
  /// Empties it (a series that starts again).
  virtual void clear() = 0;
  [[nodiscard]] virtual std::size_t size() const = 0;
  /// Samples [first, first + count): a view into the store, or into `scratch` (filled).
  [[nodiscard]] virtual std::span<const double> view(std::size_t first, std::size_t count,
                                                     std::vector<double>& scratch) const = 0;
  /// Bytes of RAM it holds (its buffers; the file's pages belong to the page cache).
  [[nodiscard]] virtual std::size_t resident_bytes() const = 0;
};

class MemoryPhaseStore final : public PhaseStore {
 public:
  void append(double x) override { x_.push_back(x); }
  void clear() override { x_.clear(); }
  [[nodiscard]] std::size_t size() const override { return x_.size(); }
  [[nodiscard]] std::span<const double> view(std::size_t first, std::size_t count,
                                             std::vector<double>& scratch) const override;
  [[nodiscard]] std::size_t resident_bytes() const override { return x_.capacity() * sizeof(double); }
  [[nodiscard]] std::span<const double> data() const { return x_; }

 private:
  std::vector<double> x_;
};

/// A read-only store over phase the caller holds (the batch form).
class SpanPhaseStore final : public PhaseStore {
 public:
  explicit SpanPhaseStore(std::span<const double> x) : x_(x) {}
  void append(double /*x*/) override;  ///< throws std::logic_error: it is read-only
  void clear() override;               ///< throws std::logic_error
  [[nodiscard]] std::size_t size() const override { return x_.size(); }
  [[nodiscard]] std::span<const double> view(std::size_t first, std::size_t count,
                                             std::vector<double>& scratch) const override;
  [[nodiscard]] std::size_t resident_bytes() const override { return 0; }

 private:
  std::span<const double> x_;
};

/// Samples in a file that has no name (created in `directory` and unlinked at once, so a
/// crash leaves nothing behind). Throws std::runtime_error, naming the directory and the
/// system's reason, when it cannot be created or written (a full disk).
class FilePhaseStore final : public PhaseStore {
 public:
  explicit FilePhaseStore(const std::string& directory);
  ~FilePhaseStore() override;
  FilePhaseStore(const FilePhaseStore&) = delete;
  FilePhaseStore& operator=(const FilePhaseStore&) = delete;

  void append(double x) override;
  void clear() override;
  [[nodiscard]] std::size_t size() const override { return flushed_ + tail_.size(); }
  [[nodiscard]] std::span<const double> view(std::size_t first, std::size_t count,
                                             std::vector<double>& scratch) const override;
  [[nodiscard]] std::size_t resident_bytes() const override { return tail_.capacity() * sizeof(double); }

  /// Samples buffered before each write (64 Ki samples, 512 KiB).
  static constexpr std::size_t kTailSamples = 65536;

 private:
  void flush_tail();

  int fd_ = -1;
  std::string directory_;
  std::size_t flushed_ = 0;   ///< samples in the file
  std::vector<double> tail_;  ///< samples after them, not yet written
};

}  // namespace rlgc
