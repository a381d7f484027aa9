// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The Allan family of a phase series that keeps growing (a bench session of any length), in
// bounded memory: per averaging factor m a handful of running sums, brought up to date with
// the samples added since the last update (each update costs the new samples × factors, never
// the whole series). The phase itself lives in a PhaseStore (memory or an unlinked file):
// the differences reach back 3·m samples.
//
// Exact, not approximate: every term is the term the batch formula sums, added in the same
// order, so the result is the batch result bit for bit however the samples were split into
// updates (allan_deviation() is this engine run once over the whole series).
//
//   overlapping ADEV  σ²(τ) = Σ_i (x[i+2m] − 2x[i+m] + x[i])² / (2τ²·(N−2m))
//   ADEV              the same over i = 0, m, 2m, …
//   MDEV              Σ_j (Σ_{i=j}^{j+m−1} (x[i+2m] − 2x[i+m] + x[i]))² / (2m²τ²·(N−3m+1))
//   HDEV              Σ_i (x[i+3m] − 3x[i+2m] + 3x[i+m] − x[i])² / (6τ²·terms), i = 0, m, 2m, …
//                     (Stable32's "Hadamard"), and its overlapping form over every i
//   TDEV              τ·MDEV/√3
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/analysis/phase_store.hpp"

namespace rlgc {

class StreamingAllan {
 public:
  /// Octave factors 1, 2, 4, … ≤ N/4, added as the series grows (a new one is caught up
  /// from the start of the series once, when N reaches 4m).
  explicit StreamingAllan(const PhaseStore& phase);
  /// The given factors only (those the series is too short for wait until it is not).
  StreamingAllan(const PhaseStore& phase, std::span<const std::size_t> factors);

  /// Adds the terms the samples appended to the store since the last update make. The
  /// factors are independent: with jobs > 1 they are spread over that many threads (the
  /// sums are the same bits either way). A factor that joined late (an octave added when N
  /// reached 4m) catches up on the series at most `catch_up_limit` samples per update, so
  /// that a live update never stalls on a pass over hours of data; it is left out of the
  /// curve until it has caught up (complete()).
  void update(std::size_t catch_up_limit = kNoLimit);
  [[nodiscard]] bool complete() const;
  static constexpr std::size_t kNoLimit = static_cast<std::size_t>(-1);
  /// Threads an update may use (default 1: a live session's updates are small).
  void set_jobs(unsigned jobs) { jobs_ = jobs == 0 ? 1 : jobs; }
  /// Forgets every sum (after the store was cleared, e.g. a restarted series).
  void reset();
  /// The curve as of the last update, τ = m·tau0_s; points whose overlapping ADEV has no
  /// term yet, or that are still catching up, are left out, MDEV and HDEV are 0 until N ≥ 3m + 1.
  [[nodiscard]] std::vector<AllanPoint> curve(double tau0_s) const;
  /// Samples the sums cover.
  [[nodiscard]] std::size_t samples() const { return n_; }

  /// Samples read from the store per step of an update.
  static constexpr std::size_t kBlockSamples = 16384;
  /// Below this many terms (new samples × factors) an update stays on the calling thread.
  static constexpr std::size_t kParallelWork = std::size_t{1} << 22;

  /// One averaging factor's running sums.
  struct Factor {
    std::size_t m = 0;
    std::size_t next = 0;  ///< the next sample index this factor has not seen
    double oadev_sum = 0.0, adev_sum = 0.0, mdev_sum = 0.0, mdev_inner = 0.0, ohdev_sum = 0.0, hdev_sum = 0.0;
    std::size_t oadev_terms = 0, adev_terms = 0, mdev_terms = 0, ohdev_terms = 0, hdev_terms = 0;
  };

 private:
  using Scratch = std::array<std::vector<double>, 4>;
  void advance(Factor& f, std::size_t to, Scratch& scratch) const;

  const PhaseStore& phase_;
  bool octaves_ = true;
  unsigned jobs_ = 1;
  std::vector<Factor> factors_;
  std::size_t n_ = 0;
  Scratch scratch_;
};

}  // namespace rlgc
