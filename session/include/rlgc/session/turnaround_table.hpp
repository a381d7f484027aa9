// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The turnaround table a session kept in its recording (every turnaround of its first
// compensator: the fitted and applied step, the fit's σ, the model's health), read back for
// any span of card time. A closed file's own index of the table (linked back from its end
// chunk) names the chunks that overlap the span, so a minute of an overnight run costs a few
// reads; a file without one (cut short, or older) has its chunk headers walked instead and
// only the overlapping table chunks read.
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/compensator/gyro_compensator.hpp"

namespace rlgc::session {

struct TurnaroundQuery {
  double from_s = 0.0;                                     ///< card time, inclusive
  double to_s = std::numeric_limits<double>::infinity();   ///< inclusive
  std::optional<std::size_t> gyro;                         ///< nullopt: every gyro
};

/// What one gyro's rows in the span say.
struct TurnaroundSpanFigures {
  std::size_t gyro = 0;
  std::uint64_t rows = 0;
  std::uint64_t estimated = 0;  ///< rows with a step estimate
  std::uint64_t chattered = 0;  ///< rows with chatter merged (reversals > 1)
  std::array<std::uint64_t, 5> health{};  ///< by ModelHealth (not_used, learning, consistent, blended, fallback)
  double first_s = 0.0, last_s = 0.0;
  double rms_applied_rad = 0.0;  ///< RMS of the applied steps (estimated rows)
  /// Median of the fits' own σ (rows that have one); nullopt when none has.
  std::optional<double> median_fit_sigma_rad;
  [[nodiscard]] nlohmann::json to_json() const;
};

struct TurnaroundSpan {
  std::string file;
  TurnaroundQuery query;
  std::uint64_t rows_read = 0;        ///< rows in the chunks read (in the span or not)
  std::uint64_t chunks_read = 0;      ///< turnaround-table chunks decoded
  std::uint64_t chunks_skipped = 0;   ///< chunks passed over by their header
  std::uint64_t rows_of_unknown_gyros = 0;  ///< rows naming a gyro the metadata does not (not counted)
  bool has_table = false;             ///< the file holds a turnaround table at all
  bool by_index = false;              ///< the chunks were found by the file's table index
  std::string walk_reason;            ///< why not by the index (empty if by it)
  /// What made it, as the recording's metadata says ({"compensator", "estimators"}; null
  /// for files written before the metadata said so).
  nlohmann::json made_by;
  std::vector<TurnaroundSpanFigures> gyros;  ///< in gyro order, those with rows
  std::vector<std::string> problems;  ///< damaged chunks met on the way
  [[nodiscard]] nlohmann::json to_json() const;
};

/// Reads the rows of `query` from recording `path`, calling `row` for each (in file order:
/// gyro by gyro within a block, blocks in time order). Throws SessionError(config) if the file
/// is not a recording, the span is empty or reversed.
TurnaroundSpan read_turnaround_table(const std::string& path, const TurnaroundQuery& query,
                                     const std::function<void(const TurnaroundRecord&)>& row = {});

}  // namespace rlgc::session
