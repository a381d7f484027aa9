// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A session's edge-fit cache (rec::EdgeFitReader/Writer). Of a file source: every
// compensator's gyros on the edges' angle take what an earlier replay of the file fitted,
// where it matches window by window, and the first compensator's fits are written for the
// next replay. Of a session that records (a card, the virtual card): the first compensator's
// fits are written beside the new recording, keyed to it once it is closed, for its first
// replay. The results are those of fitting every window (DitherStripper::use_fits).
#include <memory>
#include <string>
#include <vector>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/replay/edge_fit_file.hpp"

namespace rlgc::session::detail {

class EdgeFitCache {
 public:
  enum class Of { replayed_file, new_recording };
  /// Hands the feeds and logs to the compensators; `notes` says what could not be read or
  /// written.
  EdgeFitCache(Of of, const std::string& file, std::vector<Compensator>& compensators, std::vector<std::string>& notes);
  /// After the session (a new recording's: once it is closed; `recording_whole`: nothing was
  /// dropped or failed): this session's fits put in place where the cache read did not
  /// already hold them all, and a note of what was taken and written.
  void finish(const std::vector<Compensator>& compensators, std::vector<std::string>& notes, bool recording_whole = true);
  [[nodiscard]] Of of() const { return of_; }
  /// Whether every gyro of compensator c on the edges' angle has earlier fits to take.
  [[nodiscard]] bool feeds_every_gyro(std::size_t c, const Compensator& compensator) const;
  /// The session failed: nothing is written.
  void abandon();

 private:
  /// The cache's directory, when no file is left in it.
  void remove_directory_if_empty() const;

  Of of_;
  std::string file_;
  std::vector<std::vector<std::unique_ptr<rec::EdgeFitReader>>> readers_;  // [compensator][gyro]
  std::vector<std::unique_ptr<rec::EdgeFitWriter>> writers_;               // [gyro], the first compensator's
};

}  // namespace rlgc::session::detail
