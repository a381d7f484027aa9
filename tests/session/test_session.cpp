// SPDX-License-Identifier: GPL-3.0-or-later
// The session engine: profiles in layers (flag > profile > recording > default) with every
// override noted, profiles matched to gyros, embedded in recordings and used by replay;
// several compensators on one stream; stopping from another thread; observers and sinks.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/replay/chunk_codec.hpp"
#include "rlgc/replay/recording_reader.hpp"
#include "rlgc/session/csv_export.hpp"
#include "rlgc/session/turnaround_table.hpp"
#include "rlgc/session/result_collector.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/session_error.hpp"

using namespace rlgc;
using namespace rlgc::session;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rlgc_test_session_" + name)).string();
}

SessionConfig sim_config(double duration_s) {
  SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = Pacing::max;
  c.duration_s = duration_s;
  c.arw_refresh_s = 0.0;
  return c;
}

std::string write_profile(const std::string& name, const calib::GyroProfile& p) {
  const std::string path = temp_path(name);
  std::ofstream(path) << calib::to_toml(p);
  return path;
}

calib::GyroProfile profile_for(const std::string& serial) {
  calib::GyroProfile p;
  p.gyro.serial = serial;
  return p;
}

bool has_note(const SessionStart& s, const std::string& words) {
  for (const std::string& n : s.notes) {
    if (n.find(words) != std::string::npos) return true;
  }
  return false;
}

std::size_t count_notes(const SessionStart& s, const std::string& words) {
  std::size_t n = 0;
  for (const std::string& note : s.notes) n += note.find(words) != std::string::npos ? 1U : 0U;
  return n;
}

SessionError error_of(const SessionConfig& c) {
  try {
    Session s(c);
  } catch (const SessionError& e) {
    return e;
  }
  return SessionError(ErrorKind::io, "no error");
}

/// Records `duration_s` of the virtual gyro with `edit` applied to the config.
std::string record(const std::string& name, double duration_s, const std::function<void(SessionConfig&)>& edit = {}) {
  SessionConfig c = sim_config(duration_s);
  c.recording.enabled = true;
  c.recording.path = temp_path(name);
  if (edit) edit(c);
  Session s(c);
  const SessionSummary r = s.run();
  EXPECT_TRUE(r.recording && r.recording->error.empty());
  return c.recording.path;
}

}  // namespace

TEST(Session, FlagOverProfileOverRecordingOverDefault) {
  // The recording says warm-up 100 and forgetting 0.999 (its live run's flags).
  const std::string rlg = record("layers.rlg", 1.0, [](SessionConfig& c) {
    c.overrides.estimator.warmup = 100;
    c.overrides.estimator.forgetting = 0.999;
  });
  calib::GyroProfile p = profile_for("SIM-0");
  p.estimator.fit = 12;
  p.estimator.skip = 2;
  p.estimator.warmup = 150;
  const std::string toml = write_profile("layers.toml", p);
  SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.profile_paths = {toml};
  c.overrides.estimator.fit = 8;
  Session s(c);
  const GyroCompensatorConfig& g = s.start().gyros.at(0).compensators.at(0);
  EXPECT_EQ(g.estimator.fit, 8);              // flag over profile
  EXPECT_EQ(g.estimator.skip, 2);             // profile over recording
  EXPECT_EQ(g.estimator.model_warmup, 150);   // profile over recording
  EXPECT_EQ(g.estimator.forgetting, 0.999);   // recording over default
  EXPECT_EQ(g.estimator.paper_points, EstimatorSettings{}.paper_points);  // default
  // Every override is said once, naming both sides.
  EXPECT_EQ(count_notes(s.start(), "estimator.fit = 8 from the flags overrides 12 from profile " + toml), 1U);
  EXPECT_TRUE(has_note(s.start(), "estimator.warmup = 150 from profile " + toml + " overrides 100 from recording"));
  EXPECT_TRUE(has_note(s.start(), "estimator.skip = 2 from profile"));
  EXPECT_EQ(s.start().gyros[0].profile_source, toml);
  std::filesystem::remove(rlg);
  std::filesystem::remove(toml);
}

TEST(Session, GeometryFromAFlagReplacesARecordedK) {
  const std::string rlg = record("k.rlg", 0.5);
  SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.overrides.gyro.perimeter_m = 0.34;
  Session s(c);
  const double k = s.start().gyros[0].compensators[0].k_fringes_per_rad;
  EXPECT_NEAR(k, scale_factor_fringes_per_rad(CavityShape::triangle, 0.34, kHeNeWavelength_m), 1e-6);
  EXPECT_TRUE(has_note(s.start(), "from the geometry given by the flags replaces K"));
  std::filesystem::remove(rlg);
}

TEST(Session, AProfileForAGyroNotOnTheSourceIsAnError) {
  const std::string toml = write_profile("g9.toml", profile_for("G9"));
  SessionConfig c = sim_config(1.0);
  c.profile_paths = {toml};
  const SessionError e = error_of(c);
  EXPECT_EQ(e.kind(), ErrorKind::config);
  EXPECT_EQ(e.field(), "profile");
  EXPECT_NE(std::string(e.what()).find("gyro G9 is not on this source (its gyros: SIM-0)"), std::string::npos) << e.what();
  const std::string other = write_profile("sim0.toml", profile_for("SIM-0"));
  c.profile_paths = {other, other};
  EXPECT_NE(std::string(error_of(c).what()).find("both describe gyro SIM-0"), std::string::npos);
  c.profile_paths = {temp_path("missing.toml")};
  EXPECT_EQ(error_of(c).field(), "profile");
  std::filesystem::remove(toml);
  std::filesystem::remove(other);
}

TEST(Session, AProfileFindsItsGyroByCardAndGroup) {
  calib::GyroProfile p = profile_for("G-SECOND");
  p.readout.card = "virtual-card seed 1";
  p.readout.group = 1;
  p.estimator.fit = 9;
  const std::string toml = write_profile("group.toml", p);
  SessionConfig c = sim_config(1.0);
  c.source.simulator.gyros.resize(2);
  c.profile_paths = {toml};
  Session s(c);
  ASSERT_EQ(s.start().gyros.size(), 2U);
  EXPECT_EQ(s.start().gyros[0].serial, "SIM-0");
  EXPECT_EQ(s.start().gyros[1].serial, "G-SECOND");
  EXPECT_EQ(s.start().gyros[1].slot, "SIM-1");
  EXPECT_EQ(s.start().gyros[1].compensators[0].estimator.fit, 9);
  EXPECT_EQ(s.start().gyros[0].compensators[0].estimator.fit, EstimatorSettings{}.fit);
  std::filesystem::remove(toml);
}

TEST(Session, AProfileDirectoryGivesEachGyroItsNewestProfile) {
  const auto dir = std::filesystem::path(temp_path("dir"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  calib::GyroProfile old_one = profile_for("SIM-0");
  old_one.estimator.fit = 7;
  calib::GyroProfile new_one = profile_for("SIM-0");
  new_one.estimator.fit = 11;
  calib::GyroProfile stranger = profile_for("OTHER");
  std::ofstream(dir / calib::profile_file_name("SIM-0", "20261201")) << calib::to_toml(old_one);
  std::ofstream(dir / calib::profile_file_name("SIM-0", "20261210")) << calib::to_toml(new_one);
  std::ofstream(dir / calib::profile_file_name("OTHER", "20261210")) << calib::to_toml(stranger);
  SessionConfig c = sim_config(1.0);
  c.profile_dir = dir.string();
  Session s(c);
  EXPECT_EQ(s.start().gyros[0].compensators[0].estimator.fit, 11);
  EXPECT_TRUE(has_note(s.start(), "SIM-0-20261210.toml (the newest of 2)"));
  std::filesystem::remove_all(dir);
}

TEST(Session, RecordingsEmbedTheProfileAndReplayReproducesTheLiveRunWithoutIt) {
  calib::GyroProfile p = profile_for("SIM-0");
  p.estimator.kind = EstimatorKind::joint;
  p.estimator.fit = 12;
  p.estimator.skip = 2;
  const std::string toml = write_profile("embed.toml", p);
  const std::string rlg = temp_path("embed.rlg");
  SessionConfig live = sim_config(2.0);
  live.profile_paths = {toml};
  live.recording.enabled = true;
  live.recording.path = rlg;
  Session a(live);
  auto live_results = std::make_shared<ResultCollector>();
  a.subscribe(live_results);
  (void)a.run();
  std::filesystem::remove(toml);  // the replay must not need it

  const rec::RecordingReader reader(rlg);
  const rec::RecordedGyro& g = reader.metadata().gyros.at(0);
  ASSERT_TRUE(g.profile);
  EXPECT_EQ(g.profile->source, toml);
  EXPECT_EQ(g.profile->source_hash.size(), 16U);
  EXPECT_EQ(g.profile->hash, calib::profile_hash(g.profile->toml));
  const calib::LoadedProfile embedded = calib::parse_profile(g.profile->toml, "embedded");
  EXPECT_EQ(*embedded.profile.estimator.fit, 12);

  SessionConfig replay;
  replay.source.spec = "replay:" + rlg;
  Session b(replay);
  auto replay_results = std::make_shared<ResultCollector>();
  b.subscribe(replay_results);
  (void)b.run();
  const auto& lt = live_results->results()[0][0].turns;
  const auto& rt = replay_results->results()[0][0].turns;
  ASSERT_EQ(lt.size(), rt.size());
  ASSERT_GT(lt.size(), 1500U);
  for (std::size_t i = 0; i < lt.size(); ++i) ASSERT_EQ(lt[i].applied_step_rad, rt[i].applied_step_rad) << i;
  EXPECT_EQ(b.start().gyros[0].compensators[0].estimator.kind, EstimatorKind::joint);
  std::filesystem::remove(rlg);
}

TEST(Session, ASingleChannelRecordingReplaysAsSingleChannel) {
  const std::string rlg = record("single.rlg", 0.5, [](SessionConfig& c) {
    c.source.simulator.gyros[0].detector.quadrature = false;
    c.overrides.estimator.kind = EstimatorKind::none;
  });
  SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.overrides.estimator.kind = EstimatorKind::none;
  Session s(c);
  EXPECT_EQ(s.start().gyros[0].compensators[0].mode, DecodeMode::single_channel);
  // and a compensating estimator is refused with the reason, not run as quadrature
  c.overrides.estimator.kind = EstimatorKind::joint;
  const SessionError e = error_of(c);
  EXPECT_EQ(e.field(), "channels");
  std::filesystem::remove(rlg);
}

TEST(Session, SeveralCompensatorsSeeTheVeryStreamEachWouldAlone) {
  SessionConfig both = sim_config(2.0);
  both.compensators = {CompensatorSpec{"joint", {}}, CompensatorSpec{"model", {}}};
  both.compensators[0].estimator.kind = EstimatorKind::joint;
  both.compensators[1].estimator.kind = EstimatorKind::model;
  Session s(both);
  auto collected = std::make_shared<ResultCollector>();
  s.subscribe(collected);
  const SessionSummary r = s.run();
  ASSERT_EQ(r.gyros[0].compensations.size(), 2U);
  EXPECT_EQ(r.gyros[0].compensations[0].estimator, EstimatorKind::joint);
  EXPECT_EQ(r.gyros[0].compensations[1].compensator, "model");
  EXPECT_TRUE(r.gyros[0].to_json().contains("compensators"));
  SessionConfig alone = sim_config(2.0);
  alone.overrides.estimator.kind = EstimatorKind::model;
  Session m(alone);
  auto only = std::make_shared<ResultCollector>();
  m.subscribe(only);
  (void)m.run();
  const auto& a = collected->results()[1][0].turns;
  const auto& b = only->results()[0][0].turns;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i].applied_step_rad, b[i].applied_step_rad);
}

TEST(Session, StopsFromAnotherThreadAndSnapshotsArrive) {
  struct Snapshots final : SessionObserver {
    std::vector<SessionSnapshot> seen;
    bool ended = false;
    [[nodiscard]] std::string_view name() const override { return "snapshots"; }
    void on_snapshot(const SessionSnapshot& s) override { seen.push_back(s); }
    void on_end(const SessionSummary&) override { ended = true; }
  };
  SessionConfig c = sim_config(0.0);  // until stopped
  c.source.pacing = Pacing::automatic;  // the virtual gyro in real time
  c.snapshot_interval_s = 0.05;
  c.arw_refresh_s = 0.1;
  Session s(c);
  auto snaps = std::make_shared<Snapshots>();
  s.subscribe(snaps);
  SessionSummary r;
  std::jthread runner([&](std::stop_token stop) { r = s.run(stop); });
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  runner.request_stop();
  runner.join();
  EXPECT_EQ(r.ended, "stopped");
  EXPECT_GT(r.card_time_s, 0.3);
  EXPECT_LT(r.card_time_s, 3.0);
  EXPECT_TRUE(snaps->ended);
  ASSERT_GT(snaps->seen.size(), 3U);
  EXPECT_EQ(snaps->seen.back().gyros.size(), 1U);
  EXPECT_GT(snaps->seen.back().gyros[0].turnarounds, 0U);
  EXPECT_TRUE(r.pacing_max_lag_s.has_value());
}

TEST(Session, CsvExportIsASink) {
  SessionConfig c = sim_config(1.0);
  c.summarize = false;
  const std::string angle = temp_path("angle.csv");
  const std::string turns = temp_path("turns.csv");
  auto csv = std::make_shared<CsvExport>(CsvExportOptions{angle, turns});
  Session s(c);
  s.subscribe(csv);
  const SessionSummary r = s.run();
  EXPECT_TRUE(r.gyros[0].compensations.empty());  // nothing kept, only counted
  EXPECT_NEAR(static_cast<double>(csv->angle_rows()), 800.0, 2.0);
  EXPECT_NEAR(static_cast<double>(csv->turnaround_rows()), 800.0, 2.0);
  std::ifstream in(angle);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "gyro,time_s,uncompensated_arcsec,compensated_arcsec,after_reset");
  EXPECT_THROW(CsvExport(CsvExportOptions{"/nonexistent-dir/a.csv", ""}), SessionError);
  std::filesystem::remove(angle);
  std::filesystem::remove(turns);
}

TEST(Session, TheRecordingKeepsTheTurnaroundTableForAnySpanOfTheRun) {
  SessionConfig c = sim_config(3.0);
  c.recording.enabled = true;
  c.recording.path = temp_path("table.rlg");
  const std::string turns = temp_path("table_turns.csv");
  auto csv = std::make_shared<CsvExport>(CsvExportOptions{"", turns});
  Session s(c);
  s.subscribe(csv);
  const SessionSummary r = s.run();
  ASSERT_TRUE(r.recording.has_value());
  EXPECT_EQ(r.recording->turnaround_rows, csv->turnaround_rows());
  EXPECT_EQ(r.recording->turnaround_rows_dropped, 0U);
  // The CSV's times, the reference for the spans.
  std::vector<double> times;
  {
    std::ifstream in(turns);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) times.push_back(std::stod(line.substr(line.find(',') + 1)));
  }
  ASSERT_EQ(times.size(), csv->turnaround_rows());
  const TurnaroundSpan all = read_turnaround_table(c.recording.path, {});
  EXPECT_TRUE(all.has_table);
  ASSERT_TRUE(all.made_by.is_object());
  EXPECT_EQ(all.made_by["estimators"].at(0)["kind"], "model");
  EXPECT_EQ(all.made_by["estimators"].at(0)["fit"], EstimatorSettings{}.fit);
  ASSERT_EQ(all.gyros.size(), 1U);
  EXPECT_EQ(all.gyros[0].rows, times.size());
  EXPECT_GT(all.gyros[0].estimated, 0U);
  ASSERT_TRUE(all.gyros[0].median_fit_sigma_rad.has_value());
  // A second of it: exactly the rows in it, most of the file passed over by its headers.
  std::vector<TurnaroundRecord> rows;
  const TurnaroundSpan one = read_turnaround_table(c.recording.path, TurnaroundQuery{1.0, 2.0, std::nullopt},
                                                   [&](const TurnaroundRecord& t) { rows.push_back(t); });
  const auto in_span = static_cast<std::size_t>(
      std::count_if(times.begin(), times.end(), [](double t) { return t >= 1.0 && t <= 2.0; }));
  EXPECT_EQ(rows.size(), in_span);
  ASSERT_EQ(one.gyros.size(), 1U);
  EXPECT_EQ(one.gyros[0].rows, in_span);
  EXPECT_GE(one.gyros[0].first_s, 1.0);
  EXPECT_LE(one.gyros[0].last_s, 2.0);
  // Found by the file's own index of the table, from its end: only the span's chunks read.
  EXPECT_TRUE(all.by_index) << all.walk_reason;
  EXPECT_TRUE(one.by_index) << one.walk_reason;
  EXPECT_LT(one.chunks_read, all.chunks_read);
  EXPECT_EQ(one.chunks_read + one.chunks_skipped, all.chunks_read);
  // The same file cut short (no end chunk, so no index): the header walk gives the same rows.
  {
    const std::string cut = temp_path("table_cut.rlg");
    std::filesystem::copy_file(c.recording.path, cut, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(cut, std::filesystem::file_size(cut) - 1);
    std::vector<TurnaroundRecord> walked;
    const TurnaroundSpan w = read_turnaround_table(cut, TurnaroundQuery{1.0, 2.0, std::nullopt},
                                                   [&](const TurnaroundRecord& t) { walked.push_back(t); });
    EXPECT_FALSE(w.by_index);
    EXPECT_NE(w.walk_reason.find("did not close"), std::string::npos) << w.walk_reason;
    EXPECT_GT(w.chunks_skipped, 10 * w.chunks_read);
    ASSERT_EQ(walked.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(walked[i].time_s, rows[i].time_s);
      EXPECT_EQ(walked[i].applied_step_rad, rows[i].applied_step_rad);
    }
    std::filesystem::remove(cut);
  }
  // A gyro the file does not have: no rows, but a table.
  const TurnaroundSpan none = read_turnaround_table(c.recording.path, TurnaroundQuery{0.0, 10.0, std::size_t{3}});
  EXPECT_TRUE(none.has_table);
  EXPECT_TRUE(none.gyros.empty());
  EXPECT_THROW(read_turnaround_table(c.recording.path, TurnaroundQuery{2.0, 1.0, std::nullopt}), SessionError);
  EXPECT_THROW(read_turnaround_table(temp_path("no-such.rlg"), {}), SessionError);
  // A conversion (no compensator) records no table, and says so.
  const std::string bare = record("table_bare.rlg", 0.5, [](SessionConfig& k) { k.compensators.clear(); });
  EXPECT_FALSE(read_turnaround_table(bare, {}).has_table);
  std::filesystem::remove(c.recording.path);
  std::filesystem::remove(turns);
  std::filesystem::remove(bare);
}

namespace {

/// Appends one chunk (zstd, as the writer does) to the file at `path`; returns its offset.
std::uint64_t append_chunk(const std::string& path, rec::ChunkType type, std::uint64_t sequence, std::uint32_t count,
                           const std::vector<std::uint8_t>& raw) {
  std::vector<std::uint8_t> stored;
  rec::ChunkCompressor().compress(raw, 3, stored);
  rec::ChunkHeader h;
  h.type = type;
  h.codec = rec::Codec::zstd;
  h.sequence = sequence;
  h.count = count;
  h.raw_size = static_cast<std::uint32_t>(raw.size());
  h.stored_size = static_cast<std::uint32_t>(stored.size());
  h.payload_hash = rec::hash64(stored);
  const auto head = rec::pack_header(h);
  const std::uint64_t at = std::filesystem::file_size(path);
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out.write(reinterpret_cast<const char*>(head.data()), static_cast<std::streamsize>(head.size()));
  out.write(reinterpret_cast<const char*>(stored.data()), static_cast<std::streamsize>(stored.size()));
  return at;
}

}  // namespace

TEST(Session, ATableIndexThatDisagreesWithItsFileIsNotBelievedAndTheSpanIsWalked) {
  const std::string path = record("table_lying_index.rlg", 3.0, [](SessionConfig&) {});
  std::vector<TurnaroundRecord> honest;
  const TurnaroundSpan good = read_turnaround_table(path, TurnaroundQuery{1.0, 2.0, std::nullopt},
                                                    [&](const TurnaroundRecord& t) { honest.push_back(t); });
  ASSERT_TRUE(good.by_index) << good.walk_reason;
  ASSERT_GT(honest.size(), 500U);
  // The file's table chunks and its end chunk, as a walk finds them.
  std::vector<rec::IndexEntry> table;
  std::uint64_t end_at = 0;
  std::uint64_t sequence = 0;
  {
    rec::RecordingReader reader(path);
    while (auto c = reader.next()) {
      if (c->header.type == rec::ChunkType::turnarounds) {
        table.push_back(rec::IndexEntry{c->offset, c->header.first_tick, c->header.last_tick, c->header.count});
      }
      if (c->header.type == rec::ChunkType::end) end_at = c->offset;
      sequence = c->header.sequence;
    }
  }
  ASSERT_GE(table.size(), 2U);
  ASSERT_GT(end_at, 0U);
  // In place of the end chunk: an index part whose checksums are good but whose entries point
  // one byte past every table chunk (what only a faulty writer makes), and an end chunk naming it.
  std::filesystem::resize_file(path, end_at);
  std::vector<rec::IndexEntry> lying = table;
  for (rec::IndexEntry& e : lying) e.offset += 1;
  std::vector<std::uint8_t> raw;
  rec::encode_table_index(rec::kNoChunk, lying, raw);
  const std::uint64_t part_at =
      append_chunk(path, rec::ChunkType::table_index, sequence, static_cast<std::uint32_t>(lying.size()), raw);
  raw.clear();
  rec::encode_end(rec::EndRecord{0, 0, part_at}, raw);
  append_chunk(path, rec::ChunkType::end, sequence + 1, 3, raw);
  {
    rec::RecordingReader reader(path);
    std::string why;
    const auto index = reader.table_index(why);
    ASSERT_TRUE(index.has_value()) << why;  // it checks out as a chunk
    EXPECT_EQ(index->size(), table.size());
  }
  std::vector<TurnaroundRecord> walked;
  const TurnaroundSpan w = read_turnaround_table(path, TurnaroundQuery{1.0, 2.0, std::nullopt},
                                                 [&](const TurnaroundRecord& t) { walked.push_back(t); });
  EXPECT_FALSE(w.by_index);
  EXPECT_NE(w.walk_reason.find("that is not there"), std::string::npos) << w.walk_reason;
  ASSERT_EQ(walked.size(), honest.size());  // every row once: none delivered before the fallback
  for (std::size_t i = 0; i < walked.size(); ++i) {
    EXPECT_EQ(walked[i].time_s, honest[i].time_s);
    EXPECT_EQ(walked[i].fit_step_rad, honest[i].fit_step_rad);
  }
  std::filesystem::remove(path);
}

TEST(Session, NoCompensatorIsAConversion) {
  SessionConfig c = sim_config(0.5);
  c.compensators.clear();
  const SessionSummary r = Session(c).run();
  EXPECT_GT(r.events, 100000U);
  EXPECT_TRUE(r.gyros[0].compensations.empty());
}

TEST(Session, FiguresNotYetMeasuredAreNotReportedAsZeros) {
  // 5 ms: four turnarounds, fewer than the bank's predicting filter (three harmonics, six
  // unknowns) can solve for. (20 ms had been before its first solve too, when a young filter
  // re-solved only every 32 turnarounds; it now re-solves after 1/32 of those it learned.)
  const SessionSummary early = Session(sim_config(0.005)).run();
  ASSERT_FALSE(early.gyros[0].compensations.empty());
  const CompensationFigures& e = early.gyros[0].compensations[0];
  EXPECT_GT(e.model_turnarounds_learned, 0U);
  EXPECT_FALSE(e.learned_lockin_rad_per_s());
  EXPECT_NE(e.learned_lockin_rad_per_s().why_not.find("not learned yet"), std::string::npos);
  EXPECT_FALSE(e.learned_beta_rad());
  ASSERT_TRUE(e.model_health);
  EXPECT_TRUE(e.model_health->harmonics.empty());
  EXPECT_FALSE(e.model_health->mean_weight);
  const nlohmann::json j = e.to_json();
  EXPECT_TRUE(j["lockin_estimated_dps"].is_null());
  EXPECT_NE(j["not_measured"]["lockin_estimated_dps"].get<std::string>().find("not learned yet"), std::string::npos);
  EXPECT_TRUE(j["model_health"]["mean_model_weight"].is_null());
  // Every turnaround of it is in the learning phase: the truth's comparison has none to match
  // (its random walks and correlation were printed as 0.000000 and 0.0000).
  ASSERT_TRUE(e.truth);
  EXPECT_EQ(e.truth->matched, 0U);
  EXPECT_FALSE(e.rw_true_rad_per_rt_s(true));
  EXPECT_FALSE(e.rw_true_rad_per_rt_s(false));
  EXPECT_FALSE(e.truth_step_corr());
  EXPECT_TRUE(j["rw_true_compensated_deg_rth"].is_null());
  EXPECT_TRUE(j["step_corr"].is_null());
  EXPECT_TRUE(j["not_measured"].contains("step_slope"));
  // Seconds in, the model has learned the virtual gyro's Ω_L (0.05 deg/s by default) and its
  // steps are applied (after the learning phase and the settling turnarounds).
  const SessionSummary later = Session(sim_config(3.0)).run();
  const CompensationFigures& l = later.gyros[0].compensations[0];
  ASSERT_TRUE(l.learned_lockin_rad_per_s());
  EXPECT_NEAR(rad_per_s_to_deg_per_s(*l.learned_lockin_rad_per_s()), 0.05, 0.01);
  EXPECT_TRUE(l.learned_beta_rad());
  ASSERT_TRUE(l.model_health);
  ASSERT_TRUE(l.model_health->mean_weight);
  EXPECT_GT(*l.model_health->mean_weight, 0.0);
  ASSERT_TRUE(l.truth_step_corr());
  EXPECT_GT(*l.truth_step_corr(), 0.5);
  EXPECT_TRUE(l.rw_true_rad_per_rt_s(true));
}

TEST(Session, BadSettingsNameTheirField) {
  SessionConfig c = sim_config(1.0);
  c.source.spec = "usb-ish";
  EXPECT_EQ(error_of(c).field(), "source");
  c = sim_config(1.0);
  c.overrides.estimator.fit = 1;
  EXPECT_EQ(error_of(c).field(), "fit");
  c = sim_config(1.0);
  c.source.simulator.clock_hz = 0.0;
  EXPECT_EQ(error_of(c).field(), "clock");
  c = sim_config(1.0);
  c.recording.enabled = true;
  c.recording.path = "/nonexistent-dir/x.rlg";
  EXPECT_EQ(error_of(c).field(), "output");
  c = sim_config(1.0);
  c.source.spec = "replay:" + temp_path("missing.rlg");
  EXPECT_EQ(error_of(c).kind(), ErrorKind::config);
}

namespace {

void expect_same_curve(const AllanResult& a, const AllanResult& b, const std::string& what) {
  EXPECT_EQ(a.tau0_s, b.tau0_s) << what;
  EXPECT_EQ(a.samples, b.samples) << what;
  ASSERT_EQ(a.curve.size(), b.curve.size()) << what;
  ASSERT_GE(a.curve.size(), 10U) << what;
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].tau_s, b.curve[i].tau_s) << what << " " << i;
    EXPECT_EQ(a.curve[i].oadev, b.curve[i].oadev) << what << " " << i;
    EXPECT_EQ(a.curve[i].adev, b.curve[i].adev) << what << " " << i;
    EXPECT_EQ(a.curve[i].mdev, b.curve[i].mdev) << what << " " << i;
    EXPECT_EQ(a.curve[i].hdev, b.curve[i].hdev) << what << " " << i;
    EXPECT_EQ(a.curve[i].ohdev, b.curve[i].ohdev) << what << " " << i;
  }
  EXPECT_EQ(a.noise.arw, b.noise.arw) << what;
}

}  // namespace

TEST(Session, WholeSessionFiguresAreTheBatchFiguresOfEverythingItSaw) {
  // The summary is kept as running sums (bounded memory, any length); the same figures
  // computed in one batch over every record the session handed on must agree bit for bit.
  SessionConfig c = sim_config(40.0);
  c.source.simulator.gyros.resize(2);
  c.source.simulator.gyros[1].perimeter_m = 0.34;
  c.history_s = 5.0;  // the live plots' span: the figures ignore it
  Session s(c);
  auto all = std::make_shared<ResultCollector>();
  s.subscribe(all);
  const SessionSummary r = s.run();
  ASSERT_EQ(r.gyros.size(), 2U);
  for (std::size_t g = 0; g < 2; ++g) {
    const CompensationFigures& f = r.gyros[g].compensations.at(0);
    const auto& turns = all->results()[0][g].turns;
    const auto& angles = all->results()[0][g].angles;
    const auto& truth = all->truth()[g];
    const double k = s.start().gyros[g].compensators[0].k_fringes_per_rad;
    const double steady = learning_end_s(turns);
    EXPECT_EQ(f.learning_s, steady);
    EXPECT_GT(steady, 0.0);
    EXPECT_EQ(f.turnarounds_kept, turns.size());
    EXPECT_EQ(f.angle_samples, angles.size());
    EXPECT_GT(angles.size(), 39U * 800U);
    expect_same_curve(f.allan_uncompensated, allan_of_angles(angles, k, false, steady), "uncompensated");
    expect_same_curve(f.allan_compensated, allan_of_angles(angles, k, true, steady), "compensated");
    ASSERT_TRUE(f.truth.has_value());
    const TruthComparison t = compare_with_truth(turns, truth, k, 400.0);
    EXPECT_EQ(f.truth->truth_turnarounds, t.truth_turnarounds);
    EXPECT_EQ(f.truth->matched, t.matched);
    EXPECT_EQ(f.truth->learning, t.learning);
    EXPECT_EQ(f.truth->rw_uncompensated_rad_per_rt_s, t.rw_uncompensated_rad_per_rt_s);
    EXPECT_EQ(f.truth->rw_compensated_rad_per_rt_s, t.rw_compensated_rad_per_rt_s);
    EXPECT_EQ(f.truth->step_corr, t.step_corr);
    EXPECT_EQ(f.truth->step_slope, t.step_slope);
    EXPECT_GT(t.matched, 30000U);
    ASSERT_TRUE(r.gyros[g].simulator.has_value());
    const TruthSummary ts = summarize_truth(truth, r.gyros[g].simulator->k_fringes_per_rad, 400.0);
    EXPECT_EQ(r.gyros[g].simulator->truth.rw_rad_per_rt_s, ts.rw_rad_per_rt_s);
    EXPECT_EQ(r.gyros[g].simulator->truth.step_rms_rad, ts.step_rms_rad);
    EXPECT_LE(f.angle_series.size(), CompensationFigures::kAngleSeriesPoints);
    EXPECT_GE(f.angle_series.size(), CompensationFigures::kAngleSeriesPoints / 2);
  }
}

TEST(Session, AReplaysCardTimeIsTheRecordingsNotZero) {
  // The index and end chunks carry no ticks: card time must not fall back to 0 at them.
  SessionConfig c = sim_config(2.0);
  c.recording.enabled = true;
  c.recording.path = temp_path("card_time.rlg");
  (void)Session(c).run();
  SessionConfig r;
  r.source.spec = "replay:" + c.recording.path;
  const SessionSummary s = Session(r).run();
  EXPECT_NEAR(s.card_time_s, 2.0, 0.01);
  std::filesystem::remove(c.recording.path);
}
