// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/csv_export.hpp"

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "rlgc/core/units.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

std::ofstream open_csv(const std::string& field, const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) {
    throw SessionError(ErrorKind::config, fmt::format("{}: cannot write '{}': {}", field, path, std::strerror(errno)),
                       field);
  }
  out.precision(17);
  return out;
}

}  // namespace

void write_turnaround_csv_header(std::ostream& out) {
  out << "gyro,time_s,phase_minimum,vertex_phase_rad,curvature_rad_per_s2,fit_step_rad,"
         "applied_step_rad,estimated,learning,reversals,known_at_s,fit_sigma_rad,model_health,model_weight\n";
}

void write_turnaround_csv_row(std::ostream& out, const TurnaroundRecord& t) {
  out << t.gyro << ',' << t.time_s << ',' << (t.phase_minimum ? 1 : 0) << ',' << t.vertex_phase_rad << ','
      << t.curvature_rad_per_s2 << ',' << t.fit_step_rad << ',' << t.applied_step_rad << ',' << (t.estimated ? 1 : 0)
      << ',' << (t.learning ? 1 : 0) << ',' << t.reversals << ',' << t.known_at_s << ',' << t.fit_sigma_rad << ','
      << to_string(t.model_health) << ',' << t.model_weight << '\n';
}

CsvExport::CsvExport(const CsvExportOptions& options) : options_(options) {
  if (!options_.angle_path.empty()) angle_ = open_csv("angle", options_.angle_path);
  if (!options_.turns_path.empty()) turns_ = open_csv("turnarounds", options_.turns_path);
}

void CsvExport::on_start(const SessionStart& start) {
  to_arcsec_.clear();
  for (const ResolvedGyro& g : start.gyros) {
    to_arcsec_.push_back(kArcsecPerRad / (kTwoPi * g.profile.effective_k_fringes_per_rad()));
  }
  if (angle_.is_open()) angle_ << "gyro,time_s,uncompensated_arcsec,compensated_arcsec,after_reset\n";
  if (turns_.is_open()) write_turnaround_csv_header(turns_);
}

void CsvExport::on_results(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                           std::span<const AngleSample> angles) {
  if (compensator != 0) return;
  if (angle_.is_open()) {
    for (const AngleSample& a : angles) {
      const double f = to_arcsec_[a.gyro];
      angle_ << a.gyro << ',' << a.time_s << ',' << a.uncompensated_rad * f << ',' << a.compensated_rad * f << ','
             << (a.after_reset ? 1 : 0) << '\n';
    }
    angle_rows_ += angles.size();
  }
  if (turns_.is_open()) {
    for (const TurnaroundRecord& t : turns) write_turnaround_csv_row(turns_, t);
    turn_rows_ += turns.size();
  }
}

void CsvExport::on_end(const SessionSummary&) {
  for (auto* out : {&angle_, &turns_}) {
    if (out->is_open() && !out->flush()) {
      throw SessionError(ErrorKind::io, "writing the CSV failed (disk full?)",
                         out == &angle_ ? "angle" : "turnarounds");
    }
  }
}

}  // namespace rlgc::session
