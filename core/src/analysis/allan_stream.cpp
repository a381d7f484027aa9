// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/allan_stream.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace rlgc {

StreamingAllan::StreamingAllan(const PhaseStore& phase) : phase_(phase) {}

StreamingAllan::StreamingAllan(const PhaseStore& phase, std::span<const std::size_t> factors)
    : phase_(phase), octaves_(false) {
  for (const std::size_t m : factors) {
    if (m > 0) factors_.push_back(Factor{m});
  }
}

void StreamingAllan::reset() {
  if (octaves_) {
    factors_.clear();
  } else {
    for (Factor& f : factors_) f = Factor{f.m};
  }
  n_ = 0;
}

void StreamingAllan::update(std::size_t catch_up_limit) {
  const std::size_t n = phase_.size();
  if (n < n_) throw std::logic_error("the phase store shrank without a reset of its Allan sums");
  if (octaves_) {
    for (std::size_t m = factors_.empty() ? 1 : 2 * factors_.back().m; m <= n / 4; m *= 2) factors_.push_back(Factor{m});
  }
  // How far each factor goes: the new samples, and of a factor still catching up on the
  // series (one that joined late) at most catch_up_limit samples more.
  const std::size_t fresh = n - n_;
  auto target = [&](const Factor& f) {
    const std::size_t from = std::max(f.next, 2 * f.m);
    return catch_up_limit >= n ? n : std::min(n, from + fresh + catch_up_limit);
  };
  const std::size_t work = fresh * factors_.size();
  if (jobs_ <= 1 || factors_.size() < 2 || work < kParallelWork) {
    for (Factor& f : factors_) advance(f, target(f), scratch_);
  } else {
    // Longest first (a factor's cost is its new samples, the same for all but those catching
    // up), handed out one at a time.
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      Scratch scratch;
      for (std::size_t i = next++; i < factors_.size(); i = next++) {
        Factor& f = factors_[factors_.size() - 1 - i];
        advance(f, target(f), scratch);
      }
    };
    std::vector<std::thread> helpers;
    for (unsigned j = 1; j < std::min<std::size_t>(jobs_, factors_.size()); ++j) helpers.emplace_back(worker);
    worker();
    for (std::thread& t : helpers) t.join();
  }
  n_ = n;
}

bool StreamingAllan::complete() const {
  return std::all_of(factors_.begin(), factors_.end(), [&](const Factor& f) { return f.next >= n_; });
}

/// The second difference d that starts at sample i, into the (overlapping) Allan sums.
inline void add_second_difference(StreamingAllan::Factor& f, double d, std::size_t i) {
  f.oadev_sum += d * d;
  ++f.oadev_terms;
  if (i % f.m == 0) {
    f.adev_sum += d * d;
    ++f.adev_terms;
  }
}

void StreamingAllan::advance(Factor& f, std::size_t to, Scratch& scratch) const {
  const std::size_t m = f.m;
  // Sample k closes the second difference that starts at k − 2m and the third difference
  // that starts at k − 3m; before 2m it closes nothing.
  std::size_t k0 = std::max(f.next, 2 * m);
  while (k0 < to) {
    // One block, never straddling 3m (from there on the third differences start).
    std::size_t k1 = std::min(to, k0 + kBlockSamples);
    if (k0 < 3 * m) k1 = std::min(k1, 3 * m);
    const std::size_t len = k1 - k0;
    const std::span<const double> x0 = phase_.view(k0, len, scratch[0]);
    const std::span<const double> x1 = phase_.view(k0 - m, len, scratch[1]);
    const std::span<const double> x2 = phase_.view(k0 - 2 * m, len, scratch[2]);
    if (k0 < 3 * m) {
      for (std::size_t j = 0; j < len; ++j) {
        const std::size_t i = k0 + j - 2 * m;
        const double d = x0[j] - 2.0 * x1[j] + x2[j];
        add_second_difference(f, d, i);
        // The first modified-Allan average: the first m second differences.
        f.mdev_inner += d;
        if (i == m - 1) {
          f.mdev_sum += f.mdev_inner * f.mdev_inner;
          ++f.mdev_terms;
        }
      }
    } else {
      const std::span<const double> x3 = phase_.view(k0 - 3 * m, len, scratch[3]);
      for (std::size_t j = 0; j < len; ++j) {
        const std::size_t i = k0 + j - 2 * m;
        const double d = x0[j] - 2.0 * x1[j] + x2[j];
        add_second_difference(f, d, i);
        // The average slides by one: the difference m back leaves it.
        const double d_old = x1[j] - 2.0 * x2[j] + x3[j];
        f.mdev_inner += d - d_old;
        f.mdev_sum += f.mdev_inner * f.mdev_inner;
        ++f.mdev_terms;
        const double h = x0[j] - 3.0 * x1[j] + 3.0 * x2[j] - x3[j];
        f.ohdev_sum += h * h;
        ++f.ohdev_terms;
        if ((i - m) % m == 0) {
          f.hdev_sum += h * h;
          ++f.hdev_terms;
        }
      }
    }
    k0 = k1;
  }
  f.next = std::max(f.next, to);
}

std::vector<AllanPoint> StreamingAllan::curve(double tau0_s) const {
  std::vector<AllanPoint> out;
  for (const Factor& f : factors_) {
    if (f.oadev_terms == 0 || f.next < n_) continue;  // nothing yet, or still catching up
    const double tau = static_cast<double>(f.m) * tau0_s;
    const double mm = static_cast<double>(f.m);
    AllanPoint pt;
    pt.tau_s = tau;
    pt.m = f.m;
    pt.oadev = std::sqrt(f.oadev_sum / (2.0 * tau * tau * static_cast<double>(f.oadev_terms)));
    pt.adev = std::sqrt(f.adev_sum / (2.0 * tau * tau * static_cast<double>(f.adev_terms)));
    if (n_ >= 3 * f.m + 1) {
      pt.mdev = std::sqrt(f.mdev_sum / (2.0 * mm * mm * tau * tau * static_cast<double>(f.mdev_terms)));
      pt.tdev = tau * pt.mdev / std::sqrt(3.0);
      pt.hdev = std::sqrt(f.hdev_sum / (6.0 * tau * tau * static_cast<double>(f.hdev_terms)));
      pt.ohdev = std::sqrt(f.ohdev_sum / (6.0 * tau * tau * static_cast<double>(f.ohdev_terms)));
    }
    set_oadev_bounds(pt, n_);
    out.push_back(pt);
  }
  return out;
}

}  // namespace rlgc
