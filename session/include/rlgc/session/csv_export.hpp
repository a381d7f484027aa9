// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A sink that writes what the first compensator produces as CSV: the dither-free angle at
// every pick-off (uncompensated and compensated, arcsec) and the turnaround table.
#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include "rlgc/session/session_observer.hpp"

namespace rlgc::session {

/// The turnaround table's CSV columns (`--turnarounds`, `rlgc turnarounds --csv`).
void write_turnaround_csv_header(std::ostream& out);
void write_turnaround_csv_row(std::ostream& out, const TurnaroundRecord& t);

struct CsvExportOptions {
  std::string angle_path;  ///< "" none
  std::string turns_path;  ///< "" none
};

class CsvExport final : public SessionObserver {
 public:
  /// Opens the files now (SessionError(config) naming "angle" or "turnarounds" if one
  /// cannot be written), so that a bad path fails before a long session.
  explicit CsvExport(const CsvExportOptions& options);

  [[nodiscard]] std::string_view name() const override { return "csv export"; }
  void on_start(const SessionStart& start) override;
  void on_results(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                  std::span<const AngleSample> angles) override;
  /// Flushes; throws SessionError(io) if the disk refused the data.
  void on_end(const SessionSummary& summary) override;

  [[nodiscard]] std::uint64_t angle_rows() const { return angle_rows_; }
  [[nodiscard]] std::uint64_t turnaround_rows() const { return turn_rows_; }

 private:
  CsvExportOptions options_;
  std::ofstream angle_;
  std::ofstream turns_;
  std::vector<double> to_arcsec_;  // per gyro: beat phase (rad) → angle (arcsec)
  std::uint64_t angle_rows_ = 0;
  std::uint64_t turn_rows_ = 0;
};

}  // namespace rlgc::session
