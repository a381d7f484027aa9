// SPDX-License-Identifier: GPL-3.0-or-later
// The recording: round trip, replay identical to live, and what survives a crash, a kill, a
// full disk and damage.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/replay/chunk_codec.hpp"
#include "rlgc/replay/recording_reader.hpp"
#include "rlgc/replay/recording_scan.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/replay/replay_source.hpp"

using namespace rlgc;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rlgc_test_rec_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

rec::RecordingMetadata metadata_for(const sim::VirtualCard& card) {
  rec::RecordingMetadata m;
  m.source_kind = "sim";
  m.channels = card.info().channels;
  rec::RecordedGyro g;
  g.serial = "SIM-0";
  g.k_fringes_per_rad = card.config().gyros[0].k_fringes_per_rad();
  g.dither_freq_hz = 400.0;
  m.gyros.push_back(g);
  return m;
}

GyroCompensatorConfig config_for(double k) {
  GyroCompensatorConfig c;
  c.estimator.kind = EstimatorKind::model;
  c.k_fringes_per_rad = k;
  return c;
}

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

/// Records `duration_s` of the default virtual gyro; returns the live compensator's outputs.
struct Live {
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  std::uint64_t events = 0;
};

Live record(const std::string& path, double duration_s, rec::WriterOptions wo = {}, bool table = false) {
  sim::VirtualCardConfig cfg;
  cfg.duration_s = duration_s;
  sim::VirtualCard card(cfg);
  Compensator comp(card.info().channels, card.info().clock, {config_for(cfg.gyros[0].k_fringes_per_rad())});
  rec::RecordingWriter writer(path, metadata_for(card), card.info().clock, wo);
  Live live;
  EventBlock b;
  while (card.read(b)) {
    EXPECT_TRUE(writer.push(b));
    comp.process(b);
    const std::size_t before = live.turns.size();
    comp.take(live.turns, live.angles);
    if (table) {
      EXPECT_TRUE(writer.push_results(std::span(live.turns).subspan(before)));
    }
    live.events += b.events.size();
  }
  const rec::WriterStats st = writer.close();
  if (table) {
    EXPECT_EQ(st.results_written, live.turns.size());
  }
  EXPECT_TRUE(st.error.empty()) << st.error;
  EXPECT_EQ(st.events_written, live.events);
  return live;
}

}  // namespace

TEST(ChunkCodec, EventsRoundTripIncludingHighChannels) {
  std::vector<CrossingEvent> ev{{100, 0, Edge::rising}, {100, 1, Edge::falling}, {5000, 14, Edge::rising},
                                {5001, 15, Edge::falling}, {1ULL << 40U, 300, Edge::rising}};
  std::vector<std::uint8_t> raw;
  rec::encode_events(ev, 100, raw);
  std::vector<CrossingEvent> back;
  ASSERT_TRUE(rec::decode_events(raw, 100, static_cast<std::uint32_t>(ev.size()), back));
  EXPECT_EQ(back, ev);
  back.clear();
  EXPECT_FALSE(rec::decode_events(raw, 100, static_cast<std::uint32_t>(ev.size() + 1), back));
  raw.pop_back();
  back.clear();
  EXPECT_FALSE(rec::decode_events(raw, 100, static_cast<std::uint32_t>(ev.size()), back));
  // A failed decode leaves what the vector held; a count no payload of this size can hold
  // (each event takes a byte at least) fails before anything is sized by it.
  back.assign(1, CrossingEvent{1, 2, Edge::rising});
  EXPECT_FALSE(rec::decode_events(raw, 100, static_cast<std::uint32_t>(ev.size()), back));
  EXPECT_EQ(back, std::vector<CrossingEvent>(1, CrossingEvent{1, 2, Edge::rising}));
  EXPECT_FALSE(rec::decode_events(raw, 100, 0xffffffffU, back));
  EXPECT_EQ(back.size(), 1U);
}

TEST(ChunkCodec, EventsRoundTripAtEveryVarintLength) {
  // Deltas 2^k − 1 and 2^k for every k a tick delta can take (its varint has 1 … 10 bytes),
  // each followed by small ones, and channels that need the escape: all decode to what was
  // encoded. (A branch-free decoder of varints up to 8 bytes was tried against this and was
  // 25 % slower than the byte loop: the next varint's position waited on the previous one's
  // length, where the byte loop's well-predicted branches let the loads run ahead.)
  std::vector<CrossingEvent> ev;
  Tick tick = 7;
  std::uint16_t channel = 0;
  auto add = [&](Tick delta) {
    tick += delta;
    channel = static_cast<std::uint16_t>((channel * 7 + 3) % 40);  // escapes above 14
    ev.push_back(CrossingEvent{tick, channel, ev.size() % 3 == 0 ? Edge::rising : Edge::falling});
  };
  for (unsigned k = 0; k <= 58; ++k) {
    add((Tick{1} << k) - 1);
    add(Tick{1} << k);
    for (Tick d = 1; d < 4; ++d) add(d);
  }
  std::vector<std::uint8_t> raw;
  rec::encode_events(ev, 7, raw);
  std::vector<CrossingEvent> back;
  ASSERT_TRUE(rec::decode_events(raw, 7, static_cast<std::uint32_t>(ev.size()), back));
  EXPECT_EQ(back, ev);
  // And every prefix of the last few events from its own bytes (a payload ends anywhere).
  for (std::size_t n = ev.size() - 12; n <= ev.size(); ++n) {
    const std::vector<CrossingEvent> head(ev.begin(), ev.begin() + static_cast<std::ptrdiff_t>(n));
    raw.clear();
    rec::encode_events(head, 7, raw);
    back.clear();
    ASSERT_TRUE(rec::decode_events(raw, 7, static_cast<std::uint32_t>(n), back)) << n;
    EXPECT_EQ(back, head) << n;
  }
}

TEST(Recording, ReplayIsBitIdenticalToTheLiveSession) {
  const std::string path = temp_path("identical.rlg");
  const Live live = record(path, 3.0);
  rec::ReplaySource src(path);
  Compensator comp(src.info().channels, src.info().clock,
                   {config_for(src.reader().metadata().gyros[0].k_fringes_per_rad)});
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  EventBlock b;
  std::uint64_t events = 0;
  std::uint64_t truth = 0;
  while (src.read(b)) {
    comp.process(b);
    comp.take(turns, angles);
    events += b.events.size();
    truth += b.turnarounds.size();
  }
  EXPECT_EQ(events, live.events);
  EXPECT_GT(truth, 2390U);  // the truth stream is stored too
  ASSERT_EQ(turns.size(), live.turns.size());
  for (std::size_t i = 0; i < turns.size(); ++i) {
    ASSERT_EQ(turns[i].applied_step_rad, live.turns[i].applied_step_rad) << i;
    ASSERT_EQ(turns[i].time_s, live.turns[i].time_s) << i;
  }
  ASSERT_EQ(angles.size(), live.angles.size());
  for (std::size_t i = 0; i < angles.size(); ++i) ASSERT_EQ(angles[i].compensated_rad, live.angles[i].compensated_rad);
  EXPECT_TRUE(src.reader().diagnostics().clean_end);
  EXPECT_EQ(src.reader().diagnostics().end_reason, "closed cleanly");
  std::filesystem::remove(path);
}

TEST(Recording, SizeIsBelowTwoAndAHalfBytesPerEvent) {
  const std::string path = temp_path("size.rlg");
  const Live live = record(path, 5.0);
  const double bytes_per_event =
      static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(live.events);
  RecordProperty("bytes_per_event", std::to_string(bytes_per_event));
  EXPECT_LT(bytes_per_event, 2.5);
  std::filesystem::remove(path);
}

TEST(Recording, CorruptChunkIsDetectedSkippedAndTheRestReads) {
  const std::string path = temp_path("corrupt.rlg");
  const Live live = record(path, 2.0);
  auto bytes = slurp(path);
  // Flip bytes in the middle of the file: inside some chunk's payload or header.
  for (std::size_t i = 0; i < 8; ++i) bytes[bytes.size() / 2 + i] ^= 0x5a;
  spit(path, bytes);
  rec::RecordingReader reader(path);
  std::uint64_t events = 0;
  while (auto c = reader.next()) events += c->events.size();
  const auto& d = reader.diagnostics();
  EXPECT_GE(d.chunks_bad, 1U);
  EXPECT_FALSE(d.problems.empty());
  EXPECT_LT(events, live.events);
  EXPECT_GT(events, live.events * 9 / 10);  // only the damaged chunk is lost
  EXPECT_TRUE(d.clean_end);
  std::filesystem::remove(path);
}

TEST(Recording, BadFilesGetOneClearError) {
  const std::string good = temp_path("good.rlg");
  record(good, 0.2);
  const auto bytes = slurp(good);
  auto expect_error = [](const std::string& path, const std::string& words) {
    try {
      rec::RecordingReader r(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const rec::RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  const std::string truncated = temp_path("truncated.rlg");
  spit(truncated, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 40));
  expect_error(truncated, "truncated header");
  const std::string text = temp_path("text.rlg");
  spit(text, std::vector<std::uint8_t>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'});
  expect_error(text, "not an rlgc recording");
  auto newer = bytes;
  newer[8] = 9;  // format version 9
  const std::string newer_path = temp_path("newer.rlg");
  spit(newer_path, newer);
  expect_error(newer_path, "newer");
  expect_error(temp_path("missing.rlg"), "cannot read");
  for (const auto& p : {good, truncated, text, newer_path}) std::filesystem::remove(p);
}

TEST(Recording, KilledWriterLeavesEverythingUpToTheLastFlushedChunk) {
  const std::string path = temp_path("killed.rlg");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The recorder: paced at ~10× real time so it is surely mid-session when killed.
    sim::VirtualCardConfig cfg;
    cfg.duration_s = 1000.0;
    sim::VirtualCard card(cfg);
    rec::RecordingWriter writer(path, metadata_for(card), card.info().clock, rec::WriterOptions{});
    EventBlock b;
    int blocks = 0;
    while (card.read(b)) {
      writer.push(b);
      if (++blocks == 60) (void)!::write(ready[1], "x", 1);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  rec::RecordingReader reader(path);
  std::uint64_t events = 0;
  Tick last = 0;
  while (auto ch = reader.next()) {
    events += ch->events.size();
    if (!ch->events.empty()) last = ch->events.back().tick;
  }
  const auto& d = reader.diagnostics();
  EXPECT_FALSE(d.clean_end);
  EXPECT_EQ(d.chunks_bad, 0U);
  EXPECT_GT(events, 200000U);  // at least 0.5 s of data was flushed
  EXPECT_GT(last, 0U);
  EXPECT_FALSE(d.end_reason.empty());
  EXPECT_EQ(d.end_reason.find("closed cleanly"), std::string::npos) << d.end_reason;
  std::filesystem::remove(path);
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST(Recording, FullDiskIsAClearErrorAndTheFileStaysConsistent) {
  const std::string path = temp_path("full.rlg");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // as the rlgc command does
    rlimit lim{300000, 300000};     // a "disk" of 300 kB
    ::setrlimit(RLIMIT_FSIZE, &lim);
    sim::VirtualCardConfig cfg;
    cfg.duration_s = 5.0;
    sim::VirtualCard card(cfg);
    rec::RecordingWriter writer(path, metadata_for(card), card.info().clock, rec::WriterOptions{});
    EventBlock b;
    while (card.read(b)) writer.push(b);
    const rec::WriterStats st = writer.close();
    // 3: the error was reported, naming the cause.
    ::_exit(!st.error.empty() && st.error.find("too large") != std::string::npos ? 3 : 1);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  rec::RecordingReader reader(path);
  std::uint64_t events = 0;
  while (auto ch = reader.next()) events += ch->events.size();
  EXPECT_EQ(reader.diagnostics().chunks_bad, 0U);
  EXPECT_GT(events, 100000U);
  EXPECT_LE(std::filesystem::file_size(path), 300000U);
  std::filesystem::remove(path);
}

TEST(Recording, WriterDropsInsteadOfBlockingAndMarksIt) {
  const std::string path = temp_path("drops.rlg");
  sim::VirtualCardConfig cfg;
  cfg.duration_s = 1.0;
  sim::VirtualCard card(cfg);
  rec::WriterOptions wo;
  wo.queue_capacity_events = 5000;  // smaller than two blocks: some must be dropped
  rec::RecordingWriter writer(path, metadata_for(card), card.info().clock, wo);
  EventBlock b;
  std::uint64_t refused = 0;
  while (card.read(b)) refused += writer.push(b) ? 0U : b.events.size();
  const rec::WriterStats st = writer.close();
  EXPECT_GT(refused, 0U);
  EXPECT_EQ(st.events_dropped, refused);
  rec::RecordingReader reader(path);
  std::uint64_t marked = 0;
  while (auto ch = reader.next()) marked += ch->header.type == rec::ChunkType::drop ? 1U : 0U;
  EXPECT_GT(marked, 0U);
  EXPECT_TRUE(reader.diagnostics().clean_end);
  std::filesystem::remove(path);
}

TEST(Recording, RotatesBySizeAndByTimeIntoCompleteParts) {
  for (const bool by_size : {true, false}) {
    const std::string path = temp_path(by_size ? "rot_size.rlg" : "rot_time.rlg");
    rec::WriterOptions wo;
    if (by_size) {
      wo.rotate_bytes = 150000;
    } else {
      wo.rotate_s = 0.5;
    }
    const Live live = record(path, 2.0, wo);
    std::uint64_t events = 0;
    unsigned parts = 0;
    for (unsigned part = 0;; ++part) {
      const std::string p = rec::part_path(path, part);
      if (!std::filesystem::exists(p)) break;
      rec::RecordingReader reader(p);
      EXPECT_EQ(reader.metadata().part, part);
      while (auto c = reader.next()) events += c->events.size();
      EXPECT_TRUE(reader.diagnostics().clean_end) << p;
      if (by_size) {
        EXPECT_LT(std::filesystem::file_size(p), 150000U + 200000U);  // one chunk over at most
      }
      std::filesystem::remove(p);
      ++parts;
    }
    EXPECT_EQ(events, live.events);  // nothing lost between parts
    EXPECT_GE(parts, by_size ? 3U : 4U);
  }
  EXPECT_EQ(rec::part_path("/a/b/run.rlg", 2), "/a/b/run.2.rlg");
  EXPECT_EQ(rec::part_path("/a.d/run", 1), "/a.d/run.1");
}

TEST(Recording, IndexMatchesALinearScan) {
  const std::string path = temp_path("index.rlg");
  record(path, 1.0);
  rec::RecordingReader reader(path);
  std::vector<rec::IndexEntry> scanned;
  std::vector<rec::IndexEntry> stored;
  while (auto c = reader.next()) {
    if (c->header.type == rec::ChunkType::events) {
      scanned.push_back(rec::IndexEntry{c->offset, c->header.first_tick, c->header.last_tick, c->header.count});
    }
    if (c->header.type == rec::ChunkType::index) stored = c->index;
  }
  ASSERT_FALSE(scanned.empty());
  EXPECT_EQ(stored, scanned);
  std::filesystem::remove(path);
}

TEST(Recording, ALongFilesIndexIsWrittenInPartsThatTogetherMatchTheScan) {
  // Every 3 events chunks an index chunk (an overnight file: every 4 096): the writer never
  // holds the whole index, the parts in order are it, and replay time never goes back.
  const std::string path = temp_path("index_parts.rlg");
  rec::WriterOptions wo;
  wo.index_entries_per_chunk = 3;
  record(path, 1.0, wo);
  rec::RecordingReader reader(path);
  std::vector<rec::IndexEntry> scanned;
  std::vector<rec::IndexEntry> stored;
  std::size_t parts = 0;
  while (auto c = reader.next()) {
    if (c->header.type == rec::ChunkType::events) {
      scanned.push_back(rec::IndexEntry{c->offset, c->header.first_tick, c->header.last_tick, c->header.count});
    }
    if (c->header.type == rec::ChunkType::index) {
      stored.insert(stored.end(), c->index.begin(), c->index.end());
      ++parts;
      EXPECT_LE(c->index.size(), 3U);
    }
  }
  ASSERT_GT(scanned.size(), 6U);
  EXPECT_EQ(parts, (scanned.size() + 2) / 3);
  EXPECT_EQ(stored, scanned);
  EXPECT_EQ(rec::scan_recording(path).index, rec::IndexState::matches);
  // A replay's card time is the last event's, whatever tickless chunks come after it.
  rec::ReplaySource replay(path);
  EventBlock b;
  Tick latest = 0;
  while (replay.read(b)) {
    EXPECT_GE(b.complete_until_tick, latest);
    latest = b.complete_until_tick;
  }
  EXPECT_EQ(latest, scanned.back().last_tick);
  std::filesystem::remove(path);
}

namespace {

void expect_same_row(const TurnaroundRecord& a, const TurnaroundRecord& b) {
  EXPECT_EQ(a.gyro, b.gyro);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.phase_minimum, b.phase_minimum);
  EXPECT_EQ(a.vertex_phase_rad, b.vertex_phase_rad);
  EXPECT_EQ(a.curvature_rad_per_s2, b.curvature_rad_per_s2);
  EXPECT_EQ(a.fit_step_rad, b.fit_step_rad);
  EXPECT_TRUE(a.fit_sigma_rad == b.fit_sigma_rad || (std::isnan(a.fit_sigma_rad) && std::isnan(b.fit_sigma_rad)));
  EXPECT_EQ(a.applied_step_rad, b.applied_step_rad);
  EXPECT_EQ(a.estimated, b.estimated);
  EXPECT_EQ(a.learning, b.learning);
  EXPECT_EQ(a.model_health, b.model_health);
  EXPECT_TRUE(a.model_weight == b.model_weight || (std::isnan(a.model_weight) && std::isnan(b.model_weight)));
  EXPECT_EQ(a.reversals, b.reversals);
  EXPECT_EQ(a.known_at_s, b.known_at_s);
}

}  // namespace

TEST(Recording, KeepsTheTurnaroundTableAndASpanOfItIsReadByItsHeaders) {
  const std::string path = temp_path("table.rlg");
  const Live live = record(path, 3.5, {}, true);
  ASSERT_GT(live.turns.size(), 2500U);
  // Every row back, bit for bit, in order; each chunk's ticks span its rows' times.
  std::vector<TurnaroundRecord> back;
  std::size_t table_chunks = 0;
  {
    rec::RecordingReader reader(path);
    const double rate = reader.clock().rate_hz;
    while (auto c = reader.next()) {
      if (c->header.type != rec::ChunkType::turnarounds) continue;
      ++table_chunks;
      EXPECT_EQ(c->header.count, c->results.size());
      for (const TurnaroundRecord& t : c->results) {
        EXPECT_LE(static_cast<double>(c->header.first_tick), t.time_s * rate + 1.0);
        EXPECT_GE(static_cast<double>(c->header.last_tick), t.time_s * rate);
        back.push_back(t);
      }
    }
    EXPECT_TRUE(reader.diagnostics().problems.empty());
  }
  ASSERT_EQ(back.size(), live.turns.size());
  for (std::size_t i = 0; i < back.size(); ++i) expect_same_row(back[i], live.turns[i]);
  // About one table chunk per second of card time.
  EXPECT_GE(table_chunks, 3U);
  EXPECT_LE(table_chunks, 5U);
  EXPECT_EQ(rec::scan_recording(path).turnaround_rows, live.turns.size());
  // A span: the chunks outside it are passed over unread.
  rec::RecordingReader reader(path);
  const double rate = reader.clock().rate_hz;
  std::size_t rows = 0;
  rec::ChunkData c;
  while (reader.next(c, [&](const rec::ChunkHeader& h) {
    return h.type == rec::ChunkType::turnarounds && static_cast<double>(h.last_tick) >= 1.2 * rate &&
           static_cast<double>(h.first_tick) <= 1.4 * rate;
  })) {
    if (c.header.type == rec::ChunkType::turnarounds) rows += c.results.size();
  }
  EXPECT_GT(reader.diagnostics().chunks_skipped, 30U);
  EXPECT_GT(rows, 0U);
  EXPECT_LT(rows, live.turns.size() / 2);
  EXPECT_TRUE(reader.diagnostics().clean_end);
  // A replay reads the events as before: the table is not input.
  rec::ReplaySource replay(path);
  EventBlock b;
  std::uint64_t events = 0;
  while (replay.read(b)) events += b.events.size();
  EXPECT_EQ(events, live.events);
  EXPECT_TRUE(replay.reader().diagnostics().problems.empty());
  std::filesystem::remove(path);
}

TEST(Recording, TheTableIndexIsFoundFromTheEndAndACutOrDamagedOneIsRefused) {
  const std::string path = temp_path("table_index.rlg");
  rec::WriterOptions wo;
  wo.results_interval_s = 0.25;          // a table chunk every quarter second
  wo.table_index_entries_per_chunk = 3;  // the index in many linked parts
  const Live live = record(path, 3.5, wo, true);
  // The table chunks a walk meets, and the index parts it passes.
  std::vector<rec::IndexEntry> walked;
  std::size_t parts = 0;
  {
    rec::RecordingReader reader(path);
    while (auto c = reader.next()) {
      if (c->header.type == rec::ChunkType::turnarounds) {
        walked.push_back(rec::IndexEntry{c->offset, c->header.first_tick, c->header.last_tick, c->header.count});
      }
      if (c->header.type == rec::ChunkType::table_index) ++parts;
    }
    EXPECT_TRUE(reader.diagnostics().clean_end);
  }
  ASSERT_GE(walked.size(), 12U);
  EXPECT_EQ(parts, (walked.size() + 2) / 3);
  // Found from the end: the same chunks, in file order, and each is where it says.
  rec::RecordingReader reader(path);
  std::string why;
  const auto index = reader.table_index(why);
  ASSERT_TRUE(index.has_value()) << why;
  EXPECT_EQ(*index, walked);
  rec::ChunkData c;
  std::uint64_t rows = 0;
  for (const rec::IndexEntry& e : *index) {
    ASSERT_TRUE(reader.read_chunk_at(e.offset, c));
    EXPECT_EQ(c.header.type, rec::ChunkType::turnarounds);
    rows += c.results.size();
  }
  EXPECT_EQ(rows, live.turns.size());
  EXPECT_FALSE(reader.read_chunk_at(index->front().offset + 1, c));  // not a chunk boundary
  const rec::RecordingScan scan = rec::scan_recording(path);
  EXPECT_EQ(scan.table_index, rec::IndexState::matches);
  EXPECT_EQ(scan.table_index_entries, walked.size());

  // Cut short (the writer killed): no end chunk, so no index; the walk still finds the table.
  const std::string cut = temp_path("table_index_cut.rlg");
  std::filesystem::copy_file(path, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) - 10);
  {
    rec::RecordingReader r(cut);
    std::string w;
    EXPECT_FALSE(r.table_index(w).has_value());
    EXPECT_NE(w.find("did not close"), std::string::npos) << w;
  }
  // A damaged last part: refused, not half-read.
  const std::string bad = temp_path("table_index_bad.rlg");
  std::filesystem::copy_file(path, bad, std::filesystem::copy_options::overwrite_existing);
  {
    const std::uint64_t last_part_payload = [&] {
      rec::RecordingReader r(path);
      std::uint64_t at = 0;
      while (auto k = r.next()) {
        if (k->header.type == rec::ChunkType::table_index) at = k->offset + rec::kChunkHeaderSize;
      }
      return at;
    }();
    ASSERT_GT(last_part_payload, 0U);
    std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(last_part_payload));
    char byte = 0;
    f.read(&byte, 1);
    byte = static_cast<char>(byte ^ 0x5a);
    f.seekp(static_cast<std::streamoff>(last_part_payload));
    f.write(&byte, 1);
  }
  {
    rec::RecordingReader r(bad);
    std::string w;
    EXPECT_FALSE(r.table_index(w).has_value());
    EXPECT_NE(w.find("damaged"), std::string::npos) << w;
  }
  // A file without a table: the end chunk says so (an empty index, not a missing one).
  const std::string bare = temp_path("table_index_bare.rlg");
  record(bare, 0.3);
  {
    rec::RecordingReader r(bare);
    std::string w;
    const auto none = r.table_index(w);
    ASSERT_TRUE(none.has_value()) << w;
    EXPECT_TRUE(none->empty());
    EXPECT_EQ(rec::scan_recording(bare).table_index, rec::IndexState::none);
  }
  for (const auto& p : {path, cut, bad, bare}) std::filesystem::remove(p);
}

TEST(ChunkCodec, EndRecordsOfBothWritersDecode) {
  std::vector<std::uint8_t> raw;
  rec::encode_end(rec::EndRecord{7, 3, std::nullopt}, raw);  // as before the table index: two values
  rec::EndRecord back;
  ASSERT_TRUE(rec::decode_end(raw, 2, back));
  EXPECT_EQ(back.events_written, 7U);
  EXPECT_EQ(back.events_dropped, 3U);
  EXPECT_FALSE(back.table_index_offset.has_value());
  raw.clear();
  rec::encode_end(rec::EndRecord{7, 3, rec::kNoChunk}, raw);
  ASSERT_TRUE(rec::decode_end(raw, 3, back));
  ASSERT_TRUE(back.table_index_offset.has_value());
  EXPECT_EQ(*back.table_index_offset, rec::kNoChunk);
  EXPECT_FALSE(rec::decode_end(raw, 2, back));  // a count that disagrees with the payload
  EXPECT_FALSE(rec::decode_end(std::span(raw).first(8), 1, back));
  std::uint64_t previous = 0;
  std::vector<rec::IndexEntry> entries;
  raw.clear();
  const std::vector<rec::IndexEntry> part{{1000, 5, 9, 12}, {2000, 10, 19, 11}};
  rec::encode_table_index(640, part, raw);
  ASSERT_TRUE(rec::decode_table_index(raw, 2, previous, entries));
  EXPECT_EQ(previous, 640U);
  EXPECT_EQ(entries, part);
  EXPECT_FALSE(rec::decode_table_index(std::span(raw).first(10), 0, previous, entries));
}

TEST(ChunkCodec, TurnaroundTableRecordsRoundTripAndRefuseABadHealth) {
  TurnaroundRecord t;
  t.gyro = 2;
  t.time_s = 12.5;
  t.phase_minimum = true;
  t.estimated = true;
  t.model_health = ModelHealth::blended;
  t.model_weight = 0.25;
  t.reversals = 3;
  t.fit_step_rad = -1e-3;
  std::vector<std::uint8_t> raw;
  rec::encode_results(std::vector{t}, raw);
  ASSERT_EQ(raw.size(), 80U);
  std::vector<TurnaroundRecord> out;
  ASSERT_TRUE(rec::decode_results(raw, 1, out));
  ASSERT_EQ(out.size(), 1U);
  expect_same_row(out[0], t);
  EXPECT_FALSE(rec::decode_results(raw, 2, out));  // size does not match the count
  raw[5] = 9;                                      // no such model health
  EXPECT_FALSE(rec::decode_results(raw, 1, out));
}
