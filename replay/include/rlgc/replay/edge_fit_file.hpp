// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The edge-fit cache: one gyro's DitherStripper fits of a file, kept beside it so that the
// next replay takes them instead of fitting again (docs/recording-format.md, "The edge-fit
// cache"; docs/compensator.md).
//
// A file `gyro-N.efit` in `<recording>.edge-fits/`: a header naming what it was made from —
// the source file (size, modification time and its first and last 64 KiB) and the fit itself
// (edge_fit_algorithm_id) — then blocks of records, each zstd-compressed with its count and
// an XXH3 of what is stored. A block that does not check ends the feed there: the replay
// fits the rest itself. Written as `.partial-PID` and renamed when the session ends, so a
// crash leaves no cache that looks whole (the next writer removes what a writer no longer
// running left); a replay that stops early leaves a valid prefix.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rlgc/core/compensator/edge_fit.hpp"

namespace rlgc::rec {

struct EdgeFitHeader {
  std::uint32_t gyro = 0;
  std::uint64_t source_fingerprint = 0;
  std::uint64_t algorithm_id = 0;
};

/// Size, modification time and the first and last 64 KiB of a file, hashed (nullopt: it
/// cannot be read).
std::optional<std::uint64_t> source_fingerprint(const std::filesystem::path& file);

/// The fit's own fingerprint: a synthetic half-cycle train through a DitherStripper, its fits
/// hashed bit for bit. Any change to the fit (or to how this build rounds) changes it, and
/// every cache made before is then not taken. Computed once per process (≈ 1 ms).
std::uint64_t edge_fit_algorithm_id();

/// Where gyro `gyro`'s cache of `file` lives.
std::filesystem::path edge_fit_path(const std::filesystem::path& file, std::size_t gyro);

/// An earlier replay's fits, read block by block.
class EdgeFitReader final : public EdgeFitFeed {
 public:
  /// nullptr, with `why` set, when there is no cache or it was made from something else.
  static std::unique_ptr<EdgeFitReader> open(const std::filesystem::path& path, const EdgeFitHeader& expected,
                                             std::string& why);
  ~EdgeFitReader() override;
  EdgeFitReader(const EdgeFitReader&) = delete;
  EdgeFitReader& operator=(const EdgeFitReader&) = delete;

  [[nodiscard]] const EdgeFit* peek() override;
  void pop() override;
  /// Records read so far (taken or not).
  [[nodiscard]] std::uint64_t records_read() const { return read_; }
  /// Why the records ended before the file did (a bad block); empty otherwise.
  [[nodiscard]] const std::string& problem() const { return problem_; }

 private:
  explicit EdgeFitReader(std::FILE* f) : file_(f) {}
  bool load_block();

  std::FILE* file_;
  std::vector<EdgeFit> block_;
  std::size_t next_ = 0;
  std::uint64_t read_ = 0;
  bool ended_ = false;
  std::string problem_;
};

/// This replay's fits, for the next one.
class EdgeFitWriter final : public EdgeFitLog {
 public:
  /// Throws std::runtime_error when the file cannot be created.
  EdgeFitWriter(std::filesystem::path path, const EdgeFitHeader& header);
  ~EdgeFitWriter() override;  // abandons what was not committed
  EdgeFitWriter(const EdgeFitWriter&) = delete;
  EdgeFitWriter& operator=(const EdgeFitWriter&) = delete;

  void on_fit(const EdgeFit& fit) override;
  /// Writes the rest and puts the file in place of any earlier one; `source_fingerprint`, when
  /// given, replaces the header's (a recording's cache, whose file was not finished when the
  /// writer began). Throws std::runtime_error.
  void commit(std::optional<std::uint64_t> source_fingerprint = std::nullopt);
  /// Removes what was written.
  void abandon();
  [[nodiscard]] std::uint64_t records() const { return records_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void write_block();

  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::FILE* file_ = nullptr;
  std::vector<EdgeFit> block_;
  std::uint64_t records_ = 0;
  bool failed_ = false;
};

}  // namespace rlgc::rec
