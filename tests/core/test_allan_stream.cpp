// SPDX-License-Identifier: GPL-3.0-or-later
// The Allan family against Stable32's own tables (tests/data/allan), and the streaming
// engine against the batch computation: the same bits however the series is split.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/analysis/allan_stream.hpp"
#include "rlgc/core/analysis/phase_store.hpp"

using namespace rlgc;

namespace {

const std::string kData = std::string(RLGC_TEST_DATA) + "/allan/";

std::vector<double> stable32_phase() {
  std::ifstream in(kData + "phasedat_PHASE.DAT");
  std::vector<double> x;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    x.push_back(std::stod(line));
  }
  return x;
}

struct Row {
  std::size_t m = 0;
  std::size_t terms = 0;
  double sigma = 0.0;
};

std::vector<Row> stable32_table(const std::string& name) {
  std::ifstream in(kData + "phasedat_phase_dat_" + name + "_octave.txt");
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    Row r;
    double tau = 0.0;
    int alpha = 0;
    double lo = 0.0;
    f >> r.m >> tau >> r.terms >> alpha >> lo >> r.sigma;
    rows.push_back(r);
  }
  return rows;
}

/// Stable32 prints 5 significant digits.
constexpr double kStable32Digits = 6e-5;

}  // namespace

TEST(AllanStable32, EveryDeviationMatchesItsTable) {
  const std::vector<double> x = stable32_phase();
  ASSERT_EQ(x.size(), 1001U);
  const std::vector<std::size_t> factors = octave_factors(x.size());
  const std::vector<AllanPoint> curve = allan_deviation(x, 1.0, factors);
  const struct {
    const char* table;
    double AllanPoint::* value;
  } kinds[] = {{"adev", &AllanPoint::adev}, {"oadev", &AllanPoint::oadev}, {"mdev", &AllanPoint::mdev},
               {"hdev", &AllanPoint::hdev}, {"tdev", &AllanPoint::tdev}};
  for (const auto& k : kinds) {
    const std::vector<Row> rows = stable32_table(k.table);
    ASSERT_EQ(rows.size(), 8U) << k.table;
    ASSERT_EQ(curve.size(), rows.size()) << k.table;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      ASSERT_EQ(curve[i].m, rows[i].m);
      EXPECT_NEAR(curve[i].*k.value / rows[i].sigma, 1.0, kStable32Digits) << k.table << " m=" << rows[i].m;
    }
  }
}

namespace {

std::vector<double> random_walk_phase(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  double rate = 0.0;
  double phase = 1e3;  // an offset, as an angle that has turned for hours has
  for (double& v : x) {
    rate = 0.999 * rate + 1e-3 * g(rng);  // white and correlated rate noise
    phase += 1e-3 * rate + 1e-6 * g(rng);
    v = phase;
  }
  return x;
}

void expect_bitwise_equal(const std::vector<AllanPoint>& a, const std::vector<AllanPoint>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].m, b[i].m);
    EXPECT_EQ(a[i].oadev, b[i].oadev) << "m=" << a[i].m;
    EXPECT_EQ(a[i].adev, b[i].adev) << "m=" << a[i].m;
    EXPECT_EQ(a[i].mdev, b[i].mdev) << "m=" << a[i].m;
    EXPECT_EQ(a[i].hdev, b[i].hdev) << "m=" << a[i].m;
    EXPECT_EQ(a[i].ohdev, b[i].ohdev) << "m=" << a[i].m;
    EXPECT_EQ(a[i].edf, b[i].edf) << "m=" << a[i].m;
  }
}

}  // namespace

TEST(AllanStream, SpilledAndUpdatedInPiecesItIsTheBatchResultBitForBit) {
  // 300 k samples through a file store, updated after irregular pieces (some shorter than a
  // block, some spanning several of the store's writes), against one batch pass.
  const std::vector<double> x = random_walk_phase(300001, 3);
  const double tau0 = 1.25e-3;
  FilePhaseStore store(std::filesystem::temp_directory_path().string());
  StreamingAllan stream(store);
  std::mt19937_64 rng(4);
  std::uniform_int_distribution<std::size_t> piece(1, 70000);
  std::size_t fed = 0;
  std::size_t updates = 0;
  while (fed < x.size()) {
    const std::size_t n = std::min(piece(rng), x.size() - fed);
    for (std::size_t i = 0; i < n; ++i) store.append(x[fed + i]);
    fed += n;
    stream.update();
    ++updates;
    // Midway the curve is the batch curve of what has come so far.
    if (updates == 3) expect_bitwise_equal(stream.curve(tau0), allan_deviation(std::span(x).first(fed), tau0, octave_factors(fed)));
  }
  EXPECT_EQ(stream.samples(), x.size());
  const std::vector<AllanPoint> batch = allan_deviation(x, tau0, octave_factors(x.size()));
  ASSERT_EQ(batch.size(), octave_factors(x.size()).size());
  expect_bitwise_equal(stream.curve(tau0), batch);
  EXPECT_LT(store.resident_bytes(), 1U << 20);  // the series itself is on disk
}

TEST(AllanStream, ResetStartsTheSeriesAgain) {
  const std::vector<double> x = random_walk_phase(20001, 5);
  MemoryPhaseStore store;
  StreamingAllan stream(store);
  for (int i = 0; i < 5000; ++i) store.append(-x[static_cast<std::size_t>(i)]);
  stream.update();
  store.clear();
  stream.reset();
  for (const double v : x) store.append(v);
  stream.update();
  expect_bitwise_equal(stream.curve(1.0), allan_deviation(x, 1.0, octave_factors(x.size())));
}

TEST(AllanStream, HadamardIgnoresARateRampThatAllanSees) {
  // A linear rate drift (a warming gyro) raises ADEV at long τ as τ; HDEV of the ramp is 0.
  std::vector<double> x(40001);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = static_cast<double>(i);
    x[i] = 0.5e-9 * t * t;
  }
  const auto curve = allan_deviation(x, 1.0, octave_factors(x.size()));
  const AllanPoint& last = curve.back();
  EXPECT_GT(last.oadev, 1e-6);
  EXPECT_LT(last.ohdev, 1e-6 * last.oadev);
  EXPECT_LT(last.hdev, 1e-6 * last.oadev);
}

TEST(PhaseStore, FileStoreReadsBackWhatWasWrittenAcrossItsBuffer) {
  FilePhaseStore store(std::filesystem::temp_directory_path().string());
  const std::size_t n = 3 * FilePhaseStore::kTailSamples + 123;
  for (std::size_t i = 0; i < n; ++i) store.append(static_cast<double>(i) * 0.5);
  ASSERT_EQ(store.size(), n);
  std::vector<double> scratch;
  const std::size_t first = 2 * FilePhaseStore::kTailSamples + 7;  // file, then the tail
  const std::size_t count = FilePhaseStore::kTailSamples + 100;
  const std::span<const double> v = store.view(first, count, scratch);
  ASSERT_EQ(v.size(), count);
  for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(v[i], static_cast<double>(first + i) * 0.5);
  EXPECT_THROW((void)store.view(n - 1, 2, scratch), std::out_of_range);
  store.clear();
  EXPECT_EQ(store.size(), 0U);
}

TEST(PhaseStore, AnUnwritableDirectoryIsNamedInTheError) {
  try {
    FilePhaseStore store("/nonexistent-rlgc-dir");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-rlgc-dir"), std::string::npos) << e.what();
  }
}

TEST(AllanStream, ALateOctaveCatchesUpInBoundedStepsAndThenEqualsTheBatch) {
  // As in a live session: a few thousand samples per update, each update allowed to catch
  // up at most 2000 samples of an octave that joined late (when N reached 4m).
  const std::vector<double> x = random_walk_phase(400001, 8);
  MemoryPhaseStore store;
  StreamingAllan stream(store);
  constexpr std::size_t kPiece = 4000;
  constexpr std::size_t kLimit = 2000;
  bool saw_lagging = false;
  for (std::size_t fed = 0; fed < x.size();) {
    const std::size_t n = std::min(kPiece, x.size() - fed);
    for (std::size_t i = 0; i < n; ++i) store.append(x[fed + i]);
    fed += n;
    stream.update(kLimit);
    if (!stream.complete()) {
      saw_lagging = true;
      // A lagging octave is left out: every point shown is the batch point of what came so far.
      const auto shown = stream.curve(1.0);
      const auto batch = allan_deviation(std::span(x).first(fed), 1.0, octave_factors(fed));
      ASSERT_LT(shown.size(), batch.size());
      for (std::size_t i = 0; i < shown.size(); ++i) ASSERT_EQ(shown[i].oadev, batch[i].oadev);
    }
  }
  EXPECT_TRUE(saw_lagging);
  int steps = 0;
  while (!stream.complete()) {
    stream.update(kLimit);
    ASSERT_LT(++steps, 1000);
  }
  expect_bitwise_equal(stream.curve(1.0), allan_deviation(x, 1.0, octave_factors(x.size())));
}
