// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/turnaround_table.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "rlgc/replay/recording_reader.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {
namespace {

struct Accumulator {
  TurnaroundSpanFigures figures;
  double applied_sq = 0.0;
  std::vector<double> sigmas;
};

}  // namespace

nlohmann::json TurnaroundSpanFigures::to_json() const {
  nlohmann::json h;
  for (std::size_t i = 0; i < health.size(); ++i) h[std::string(to_string(static_cast<ModelHealth>(i)))] = health[i];
  nlohmann::json j{{"gyro", gyro},          {"rows", rows},       {"estimated", estimated}, {"chattered", chattered},
                   {"model_health", h},     {"first_s", first_s}, {"last_s", last_s},
                   {"rms_applied_rad", rms_applied_rad}};
  j["median_fit_sigma_rad"] = median_fit_sigma_rad ? nlohmann::json(*median_fit_sigma_rad) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json TurnaroundSpan::to_json() const {
  nlohmann::json j{{"file", file},
                   {"from_s", query.from_s},
                   {"to_s", std::isfinite(query.to_s) ? nlohmann::json(query.to_s) : nlohmann::json(nullptr)},
                   {"has_table", has_table},
                   {"made_by", made_by},
                   {"chunks_read", chunks_read},
                   {"chunks_skipped", chunks_skipped},
                   {"rows_of_unknown_gyros", rows_of_unknown_gyros},
                   {"problems", problems}};
  if (query.gyro) j["gyro"] = *query.gyro;
  j["gyros"] = nlohmann::json::array();
  for (const TurnaroundSpanFigures& g : gyros) j["gyros"].push_back(g.to_json());
  return j;
}

TurnaroundSpan read_turnaround_table(const std::string& path, const TurnaroundQuery& query,
                                     const std::function<void(const TurnaroundRecord&)>& row) {
  if (!(query.from_s >= 0.0) || !(query.to_s >= query.from_s)) {
    throw SessionError(ErrorKind::config,
                       fmt::format("from/to: the span must satisfy 0 <= from <= to (got from {} s, to {} s)", query.from_s,
                                   query.to_s),
                       "from");
  }
  std::optional<rec::RecordingReader> reader;
  try {
    reader.emplace(path);
  } catch (const rec::RecordingError& e) {
    throw SessionError(ErrorKind::config, e.what(), "file");
  }
  const double rate_hz = reader->clock().rate_hz;
  const double from_tick = query.from_s * rate_hz;
  const double to_tick = query.to_s * rate_hz;
  TurnaroundSpan span;
  span.file = path;
  span.query = query;
  span.made_by = reader->metadata().turnaround_table;
  const auto wanted = [&](const rec::ChunkHeader& h) {
    if (h.type != rec::ChunkType::turnarounds) return false;
    span.has_table = true;
    return static_cast<double>(h.last_tick) >= from_tick && static_cast<double>(h.first_tick) <= to_tick;
  };
  // Rows of a gyro the file does not describe are not counted (a row's gyro is the only
  // field that sizes anything here).
  const std::size_t gyros = std::max<std::size_t>(reader->metadata().gyros.size(), 1);
  std::vector<Accumulator> acc;
  rec::ChunkData c;
  while (reader->next(c, wanted)) {
    if (c.header.type != rec::ChunkType::turnarounds) continue;
    ++span.chunks_read;
    span.rows_read += c.results.size();
    for (const TurnaroundRecord& t : c.results) {
      if (t.time_s < query.from_s || t.time_s > query.to_s) continue;
      if (query.gyro && t.gyro != *query.gyro) continue;
      if (t.gyro >= gyros) {
        ++span.rows_of_unknown_gyros;
        continue;
      }
      if (acc.size() <= t.gyro) acc.resize(t.gyro + 1);
      Accumulator& a = acc[t.gyro];
      TurnaroundSpanFigures& f = a.figures;
      if (f.rows == 0) f.first_s = t.time_s;
      f.first_s = std::min(f.first_s, t.time_s);
      f.last_s = std::max(f.last_s, t.time_s);
      ++f.rows;
      if (t.estimated) {
        ++f.estimated;
        a.applied_sq += t.applied_step_rad * t.applied_step_rad;
      }
      if (t.reversals > 1) ++f.chattered;
      ++f.health[static_cast<std::size_t>(t.model_health)];
      if (std::isfinite(t.fit_sigma_rad)) a.sigmas.push_back(t.fit_sigma_rad);
      if (row) row(t);
    }
  }
  const rec::ReadDiagnostics& d = reader->diagnostics();
  span.chunks_skipped = d.chunks_skipped;
  span.problems = d.problems;
  for (std::size_t g = 0; g < acc.size(); ++g) {
    Accumulator& a = acc[g];
    if (a.figures.rows == 0) continue;
    a.figures.gyro = g;
    if (a.figures.estimated > 0) a.figures.rms_applied_rad = std::sqrt(a.applied_sq / static_cast<double>(a.figures.estimated));
    if (!a.sigmas.empty()) {
      const auto mid = a.sigmas.begin() + static_cast<std::ptrdiff_t>(a.sigmas.size() / 2);
      std::nth_element(a.sigmas.begin(), mid, a.sigmas.end());
      a.figures.median_fit_sigma_rad = *mid;
    }
    span.gyros.push_back(a.figures);
  }
  return span;
}

}  // namespace rlgc::session
