// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/turnaround_table.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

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
                   {"found_by", by_index ? "index" : "header walk"},
                   {"walk_reason", walk_reason},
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
  const auto overlaps = [&](std::uint64_t first_tick, std::uint64_t last_tick) {
    return static_cast<double>(last_tick) >= from_tick && static_cast<double>(first_tick) <= to_tick;
  };
  // Rows of a gyro the file does not describe are not counted (a row's gyro is the only
  // field that sizes anything here).
  const std::size_t gyros = std::max<std::size_t>(reader->metadata().gyros.size(), 1);
  std::vector<Accumulator> acc;
  const auto take = [&](const rec::ChunkData& c) {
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
  };
  rec::ChunkData c;
  std::optional<std::vector<rec::IndexEntry>> index = reader->table_index(span.walk_reason);
  if (index) {
    // Every entry the span needs is checked against the header it names before any row goes
    // out, so an index that disagrees with the file falls back to the walk with nothing
    // delivered twice.
    std::vector<std::pair<std::uint64_t, rec::ChunkHeader>> needed;  // offset, the header checked there
    for (const rec::IndexEntry& e : *index) {
      if (!overlaps(e.first_tick, e.last_tick)) continue;
      rec::ChunkHeader h;
      if (!reader->read_header_at(e.offset, h) || h.type != rec::ChunkType::turnarounds || h.first_tick != e.first_tick ||
          h.last_tick != e.last_tick || h.count != e.count) {
        span.walk_reason = fmt::format("its turnaround-table index names a chunk at byte {} that is not there", e.offset);
        index.reset();
        break;
      }
      needed.emplace_back(e.offset, h);
    }
    if (index) {
      span.by_index = true;
      span.has_table = !index->empty();
      for (const auto& [offset, h] : needed) {
        if (reader->read_chunk_at(offset, h, c)) take(c);
      }
      span.chunks_skipped = index->size() - needed.size();
    }
  }
  if (!index) {
    try {
      reader.emplace(path);  // its diagnostics start afresh for the walk
    } catch (const rec::RecordingError& e) {
      throw SessionError(ErrorKind::config, e.what(), "file");
    }
    const auto wanted = [&](const rec::ChunkHeader& h) {
      if (h.type != rec::ChunkType::turnarounds) return false;
      span.has_table = true;
      return overlaps(h.first_tick, h.last_tick);
    };
    while (reader->next(c, wanted)) {
      if (c.header.type == rec::ChunkType::turnarounds) take(c);
    }
    span.chunks_skipped = reader->diagnostics().chunks_skipped;
  }
  span.problems = reader->diagnostics().problems;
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
