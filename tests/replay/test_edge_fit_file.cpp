// SPDX-License-Identifier: GPL-3.0-or-later
// The edge-fit cache's file: records read back bit for bit, a cache of another file or fit
// refused with the reason, a damaged block ending the feed there, nothing left by a writer
// that did not commit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "rlgc/replay/edge_fit_file.hpp"
#include "support/fresh_dir.hpp"

using namespace rlgc;
using namespace rlgc::rec;

namespace {

std::filesystem::path fresh_dir(const std::string& name) { return test::fresh_dir("rlgc_test_edge_fits_" + name); }

EdgeFit fit_number(std::uint64_t i) {
  EdgeFit f;
  f.crossings = 1000 + 37 * i;
  f.last_psi_rad = 0.5 * static_cast<double>(i) - 3.25;
  f.turn_before_s = 1.25e-3 * static_cast<double>(i);
  f.turn_after_s = f.turn_before_s + 1.25e-3;
  f.omega_rad_per_s = 2513.2741228718346;
  f.outcome = i % 11 == 3 ? EdgeFit::Outcome::dropped : i % 17 == 5 ? EdgeFit::Outcome::refit : EdgeFit::Outcome::sample;
  f.runs = f.outcome == EdgeFit::Outcome::sample ? static_cast<std::uint8_t>(3 + i % 4) : 0;
  f.points = static_cast<std::int32_t>(900 + i % 50);
  f.prediction_held = i % 3 != 0;
  f.centre_s = f.turn_before_s + 0.625e-3 + 1e-9 * static_cast<double>(i);
  f.c0_psi_rad = 1e4 * std::sin(static_cast<double>(i));
  for (int r = 0; r < f.runs; ++r) {
    f.run_turn[static_cast<std::size_t>(r)] = static_cast<std::int16_t>(r - 1);
    f.run_weight[static_cast<std::size_t>(r)] = r == 1 ? 1.0 - 1e-17 * static_cast<double>(i) : 1e-16 * static_cast<double>(i);
  }
  return f;
}

void expect_equal(const EdgeFit& a, const EdgeFit& b) {
  EXPECT_TRUE(a.same_window(b));
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.runs, b.runs);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.prediction_held, b.prediction_held);
  EXPECT_EQ(a.centre_s, b.centre_s);
  EXPECT_EQ(a.c0_psi_rad, b.c0_psi_rad);
  EXPECT_EQ(a.run_turn, b.run_turn);
  EXPECT_EQ(a.run_weight, b.run_weight);
}

/// Writes n records (blocks of 4096) and commits.
void write(const std::filesystem::path& path, const EdgeFitHeader& h, std::uint64_t n) {
  EdgeFitWriter w(path, h);
  for (std::uint64_t i = 0; i < n; ++i) w.on_fit(fit_number(i));
  EXPECT_EQ(w.records(), n);
  w.commit();
}

constexpr EdgeFitHeader kHeader{1, 0x1234567890abcdefULL, 0xfeedfacecafebeefULL};

}  // namespace

TEST(EdgeFitFile, ReadsBackEveryRecordBitForBit) {
  const auto path = fresh_dir("round_trip") / "gyro-1.efit";
  constexpr std::uint64_t kRecords = 10000;  // three blocks, the last one short
  write(path, kHeader, kRecords);
  std::string why;
  auto r = EdgeFitReader::open(path, kHeader, why);
  ASSERT_TRUE(r) << why;
  for (std::uint64_t i = 0; i < kRecords; ++i) {
    const EdgeFit* f = r->peek();
    ASSERT_NE(f, nullptr) << i;
    expect_equal(*f, fit_number(i));
    r->pop();
  }
  EXPECT_EQ(r->peek(), nullptr);
  EXPECT_EQ(r->records_read(), kRecords);
  EXPECT_TRUE(r->problem().empty());
  // Nothing of the writing is left beside it.
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1U);
}

TEST(EdgeFitFile, RefusesACacheOfAnotherFileFitOrGyroAndSaysWhich) {
  const auto path = fresh_dir("refused") / "gyro-1.efit";
  write(path, kHeader, 10);
  std::string why;
  EdgeFitHeader other = kHeader;
  other.source_fingerprint ^= 1;
  EXPECT_FALSE(EdgeFitReader::open(path, other, why));
  EXPECT_EQ(why, "made from another version of the file");
  other = kHeader;
  other.algorithm_id ^= 1;
  EXPECT_FALSE(EdgeFitReader::open(path, other, why));
  EXPECT_EQ(why, "made by another version of the fit");
  other = kHeader;
  other.gyro = 2;
  EXPECT_FALSE(EdgeFitReader::open(path, other, why));
  EXPECT_EQ(why, "not an edge-fit cache of this version");
  EXPECT_FALSE(EdgeFitReader::open(path.parent_path() / "gyro-0.efit", kHeader, why));
  EXPECT_EQ(why, "none yet");
}

TEST(EdgeFitFile, ADamagedBlockEndsTheFeedWhereItIs) {
  const auto path = fresh_dir("damaged") / "gyro-1.efit";
  write(path, kHeader, 10000);
  // A byte of the second block's stored data flipped: the first block reads, then it ends.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const auto size = bytes.size();
    f.seekp(static_cast<std::streamoff>(size / 2));
    const char flipped = static_cast<char>(bytes[size / 2] ^ 0x40);
    f.write(&flipped, 1);
  }
  std::string why;
  auto r = EdgeFitReader::open(path, kHeader, why);
  ASSERT_TRUE(r) << why;
  std::uint64_t n = 0;
  while (const EdgeFit* f = r->peek()) {
    expect_equal(*f, fit_number(n));
    r->pop();
    ++n;
  }
  EXPECT_EQ(n % 4096, 0U);
  EXPECT_LT(n, 10000U);
  EXPECT_FALSE(r->problem().empty());
  // A file cut short mid-block: the whole blocks before the cut read.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 7);
  auto cut = EdgeFitReader::open(path, kHeader, why);
  ASSERT_TRUE(cut);
  n = 0;
  while (cut->peek() != nullptr) {
    cut->pop();
    ++n;
  }
  EXPECT_EQ(n % 4096, 0U);
}

TEST(EdgeFitFile, AWriterThatDoesNotCommitLeavesNothing) {
  const auto dir = fresh_dir("abandoned");
  const auto path = dir / "gyro-1.efit";
  write(path, kHeader, 5);  // an earlier cache stays in place
  {
    EdgeFitWriter w(path, kHeader);
    for (std::uint64_t i = 0; i < 5000; ++i) w.on_fit(fit_number(i + 7));
  }
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1U);
  std::string why;
  auto r = EdgeFitReader::open(path, kHeader, why);
  ASSERT_TRUE(r);
  expect_equal(*r->peek(), fit_number(0));
}

TEST(EdgeFitFile, AWriterClearsWhatDeadWritersLeft) {
  const auto dir = fresh_dir("stale");
  const auto path = dir / "gyro-1.efit";
  // A PID above the kernel's largest (pid_max is at most 2^22) is no running process; the
  // parent process is one, and another gyro's file is not this writer's to clear.
  const auto dead = dir / "gyro-1.efit.partial-999999999";
  const auto running = dir / ("gyro-1.efit.partial-" + std::to_string(::getppid()));
  const auto other = dir / "gyro-2.efit.partial-999999999";
  for (const auto& p : {dead, running, other}) std::ofstream(p) << "a writer's";
  write(path, kHeader, 3);
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(running));
  EXPECT_TRUE(std::filesystem::exists(other));
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(EdgeFitFile, FingerprintsFollowTheFileAndTheFit) {
  const auto dir = fresh_dir("fingerprint");
  const auto file = dir / "rec.rlg";
  std::ofstream(file) << std::string(200000, 'x');
  const auto a = source_fingerprint(file);
  ASSERT_TRUE(a);
  EXPECT_EQ(source_fingerprint(file), a);
  {  // the same size, one byte changed near the end
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(199990);
    f.put('y');
  }
  EXPECT_NE(source_fingerprint(file), a);
  EXPECT_FALSE(source_fingerprint(dir / "missing.rlg"));
  // The fit's fingerprint: its synthetic train fits windows, and the same each time.
  EXPECT_NE(edge_fit_algorithm_id(), 0U);
  EXPECT_EQ(edge_fit_algorithm_id(), edge_fit_algorithm_id());
  EXPECT_EQ(edge_fit_path(file, 2), dir / "rec.rlg.edge-fits" / "gyro-2.efit");
}
