// SPDX-License-Identifier: GPL-3.0-or-later
#include "edge_fit_cache.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

namespace rlgc::session::detail {

EdgeFitCache::EdgeFitCache(Of of, const std::string& file, std::vector<Compensator>& compensators,
                           std::vector<std::string>& notes)
    : of_(of), file_(file) {
  // Nothing to read or write, and no fingerprint of the fit to compute at start-up, when no
  // gyro takes its angle from the edges.
  const bool any_edges = std::any_of(compensators.begin(), compensators.end(), [](const Compensator& c) {
    for (std::size_t g = 0; g < c.gyro_count(); ++g) {
      if (c.gyro(g).angle_source() == AngleSource::edges) return true;
    }
    return false;
  });
  if (!any_edges) return;
  // A new recording's fingerprint is known when it is closed (finish).
  const std::optional<std::uint64_t> fingerprint =
      of == Of::replayed_file ? rec::source_fingerprint(file) : std::optional<std::uint64_t>{0};
  const std::uint64_t algorithm = rec::edge_fit_algorithm_id();
  if (!fingerprint || algorithm == 0) {
    notes.push_back(fmt::format("edge fits: not cached ({})", !fingerprint ? "the file cannot be fingerprinted"
                                                                             : "the fit's fingerprint fitted nothing"));
    return;
  }
  readers_.resize(compensators.size());
  std::string refused;  // why an existing cache was not taken (once)
  for (std::size_t c = 0; c < compensators.size(); ++c) {
    readers_[c].resize(compensators[c].gyro_count());
    if (c == 0) writers_.resize(compensators[c].gyro_count());
    for (std::size_t g = 0; g < compensators[c].gyro_count(); ++g) {
      if (compensators[c].gyro(g).angle_source() != AngleSource::edges) continue;
      const rec::EdgeFitHeader header{static_cast<std::uint32_t>(g), *fingerprint, algorithm};
      const auto path = rec::edge_fit_path(file, g);
      std::string why;
      if (of == Of::replayed_file) readers_[c][g] = rec::EdgeFitReader::open(path, header, why);
      if (!readers_[c][g] && !why.empty() && why != "none yet" && refused.empty()) {
        refused = fmt::format("{}: {}", path.string(), why);
      }
      if (c == 0) {
        try {
          writers_[g] = std::make_unique<rec::EdgeFitWriter>(path, header);
        } catch (const std::runtime_error& e) {
          notes.push_back(fmt::format("edge fits: not cached for gyro {} ({})", g, e.what()));
        }
      }
      compensators[c].use_edge_fits(g, readers_[c][g].get(), c == 0 ? writers_[g].get() : nullptr);
    }
  }
  if (!refused.empty()) notes.push_back(fmt::format("edge fits: the cache {}; fitted afresh", refused));
}

bool EdgeFitCache::feeds_every_gyro(std::size_t c, const Compensator& compensator) const {
  if (c >= readers_.size()) return false;
  bool any = false;
  for (std::size_t g = 0; g < compensator.gyro_count(); ++g) {
    if (compensator.gyro(g).angle_source() != AngleSource::edges) continue;
    if (!readers_[c][g]) return false;
    any = true;
  }
  return any;
}

void EdgeFitCache::finish(const std::vector<Compensator>& compensators, std::vector<std::string>& notes,
                          bool recording_whole) {
  std::optional<std::uint64_t> fingerprint;
  if (of_ == Of::new_recording) {
    fingerprint = recording_whole ? rec::source_fingerprint(file_) : std::nullopt;
    if (!fingerprint) {
      abandon();  // a recording with drops is not what the compensator saw
      return;
    }
  }
  std::uint64_t taken = 0;
  std::uint64_t windows = 0;
  std::uint64_t written = 0;
  for (std::size_t c = 0; c < readers_.size(); ++c) {
    for (std::size_t g = 0; g < readers_[c].size(); ++g) {
      const GyroCompensator& gc = compensators[c].gyro(g);
      if (gc.angle_source() != AngleSource::edges) continue;
      taken += gc.edge_fits_from_feed();
      windows += gc.edge_angle_windows() + gc.edge_angle_dropped();
      if (readers_[c][g] && !readers_[c][g]->problem().empty()) {
        notes.push_back(fmt::format("edge fits: gyro {}'s cache has {}; the rest fitted afresh", g,
                                    readers_[c][g]->problem()));
      }
    }
  }
  for (std::size_t g = 0; g < writers_.size(); ++g) {
    if (!writers_[g]) continue;
    // The cache read covered this session: it stays (it may reach further than a session
    // that stopped early). A session that fitted no window leaves nothing.
    if ((readers_[0][g] && !compensators[0].gyro(g).edge_feed_ended_s()) || writers_[g]->records() == 0) {
      writers_[g]->abandon();
      continue;
    }
    try {
      writers_[g]->commit(fingerprint);
      written += writers_[g]->records();
    } catch (const std::runtime_error& e) {
      notes.push_back(fmt::format("edge fits: not cached for gyro {} ({})", g, e.what()));
    }
  }
  if (written == 0) remove_directory_if_empty();
  if (taken > 0) {
    notes.push_back(fmt::format(
        "edge fits: {} of {} windows from the cache beside the file (written when it was recorded or replayed before)",
        taken, windows));
  }
  if (written > 0) {
    // The directory is the file's name and .edge-fits; the name is left out so that a note
    // reads the same whatever the file is called.
    notes.push_back(fmt::format("edge fits: {} windows cached beside the {} for its {} replay", written,
                                of_ == Of::new_recording ? "recording" : "file", of_ == Of::new_recording ? "first" : "next"));
  }
}

void EdgeFitCache::abandon() {
  for (auto& w : writers_) {
    if (w) w->abandon();
  }
  remove_directory_if_empty();
}

void EdgeFitCache::remove_directory_if_empty() const {
  if (writers_.empty()) return;
  // The writers made it (or found it); emptied, it would only be clutter beside the file.
  std::error_code ec;
  const std::filesystem::path dir = rec::edge_fit_path(file_, 0).parent_path();
  if (std::filesystem::is_empty(dir, ec) && !ec) std::filesystem::remove(dir, ec);
}

}  // namespace rlgc::session::detail
