// SPDX-License-Identifier: GPL-3.0-or-later
// Compensator throughput on events held in memory, per estimator, next to the time to merely
// read the same events (route each one to its gyro and touch it). One 34 cm gyro, 100 MHz;
// the dither-free angle from the pick-off, and for the model also from the edges' fit; and
// the model on three such gyros of one card (the lanes' demultiplexing of a triad).
//   taskset -c 0 build/bench/bench_compensator
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <vector>

#include "rlgc/core/compensator/carrier_moments.hpp"
#include "rlgc/core/compensator/carrier_moments_kernel.hpp"
#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/compensator/window_sink.hpp"
#include "rlgc/core/fixed_cholesky.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace {

using namespace rlgc;

constexpr double kRecorded_s = 10.0;

struct Recording {
  SourceInfo info;
  std::vector<EventBlock> blocks;
  double k = 0.0;
  std::size_t events = 0;
};

Recording record(std::size_t gyros) {
  sim::VirtualCardConfig c;
  c.duration_s = kRecorded_s;
  c.gyros[0].perimeter_m = 0.34;
  c.gyros.resize(gyros, c.gyros[0]);
  sim::VirtualCard card(c);
  Recording r;
  r.info = card.info();
  r.k = c.gyros[0].k_fringes_per_rad();
  EventBlock b;
  while (card.read(b)) {
    r.events += b.events.size();
    b.turnarounds.clear();
    b.error_samples.clear();
    r.blocks.push_back(b);
  }
  return r;
}

const Recording& recording() {
  static const Recording rec = record(1);
  return rec;
}

/// Three gyros on one card, their events interleaved as a triad's are.
const Recording& triad_recording() {
  static const Recording rec = record(3);
  return rec;
}

void BM_ReadEvents(benchmark::State& state) {
  const Recording& rec = state.range(0) == 3 ? triad_recording() : recording();
  const ChannelMap& map = rec.info.channels;
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (const EventBlock& b : rec.blocks) {
      for (const CrossingEvent& e : b.events) {
        const auto route = map.route(e.channel);
        sum += e.tick + (route ? route->gyro : 0U) + static_cast<std::uint64_t>(e.edge);
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(rec.events), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Compensate(benchmark::State& state) {
  const Recording& rec = state.range(2) == 3 ? triad_recording() : recording();
  const auto kind = static_cast<EstimatorKind>(state.range(0));
  const auto angle = static_cast<AngleSource>(state.range(1));
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  for (auto _ : state) {
    GyroCompensatorConfig g;
    g.estimator.kind = kind;
    g.k_fringes_per_rad = rec.k;
    g.angle_source = angle;
    Compensator comp(rec.info.channels, rec.info.clock,
                     std::vector<GyroCompensatorConfig>(rec.info.channels.gyro_count(), g));
    for (const EventBlock& b : rec.blocks) {
      comp.process(b);
      turns.clear();
      angles.clear();
      comp.take(turns, angles);
    }
    benchmark::DoNotOptimize(turns.data());
  }
  state.SetLabel(std::string(to_string(kind)) + ", angle from the " + std::string(to_string(angle)) +
                 (state.range(2) == 3 ? ", three gyros" : ""));
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(rec.events), benchmark::Counter::kIsIterationInvariantRate);
}

/// The model with the edges' angle, its fits from an earlier run's (the edge-fit cache a
/// replay takes, here in memory: the file's reading is not this benchmark's).
void BM_CompensateFromEdgeFits(benchmark::State& state) {
  const Recording& rec = recording();
  GyroCompensatorConfig g;
  g.estimator.kind = EstimatorKind::model;
  g.k_fringes_per_rad = rec.k;
  g.angle_source = AngleSource::edges;
  const std::vector<GyroCompensatorConfig> configs(rec.info.channels.gyro_count(), g);
  struct Log final : EdgeFitLog {
    std::vector<EdgeFit> fits;
    void on_fit(const EdgeFit& f) override { fits.push_back(f); }
  };
  struct Feed final : EdgeFitFeed {
    const std::vector<EdgeFit>* fits = nullptr;
    std::size_t next = 0;
    const EdgeFit* peek() override { return next < fits->size() ? &(*fits)[next] : nullptr; }
    void pop() override { ++next; }
  };
  std::vector<Log> logs(configs.size());
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  const auto run = [&](const std::function<void(Compensator&)>& wire) {
    Compensator comp(rec.info.channels, rec.info.clock, configs);
    wire(comp);
    for (const EventBlock& b : rec.blocks) {
      comp.process(b);
      turns.clear();
      angles.clear();
      comp.take(turns, angles);
    }
    return comp.gyro(0).edge_fits_from_feed();
  };
  (void)run([&](Compensator& c) {
    for (std::size_t i = 0; i < logs.size(); ++i) c.use_edge_fits(i, nullptr, &logs[i]);
  });
  std::vector<Feed> feeds(configs.size());
  for (std::size_t i = 0; i < feeds.size(); ++i) feeds[i].fits = &logs[i].fits;
  std::uint64_t taken = 0;
  for (auto _ : state) {
    taken = run([&](Compensator& c) {
      for (std::size_t i = 0; i < feeds.size(); ++i) {
        feeds[i].next = 0;
        c.use_edge_fits(i, &feeds[i], nullptr);
      }
    });
    benchmark::DoNotOptimize(turns.data());
  }
  if (taken != logs[0].fits.size()) state.SkipWithError("the fits were not all taken from the feed");
  state.SetLabel("model, angle from the edges, every fit from the edge-fit cache");
  state.counters["events_per_s"] =
      benchmark::Counter(static_cast<double>(rec.events), benchmark::Counter::kIsIterationInvariantRate);
}

/// The model's memory alone, per turnaround: the default bank (three harmonics, adaptive: a
/// dozen filters) learning steps of a steady gyro, each with its regressors and prediction.
void BM_LockinBank(benchmark::State& state) {
  constexpr double kK_fringes_per_rad = 1.0e5;
  constexpr double kCurvature_rad_per_s2 = 2.0e7;
  constexpr double kLockin_rad_per_s = 8.7e-4;
  constexpr std::size_t kTurnarounds = 1 << 14;
  LockinModel model(kK_fringes_per_rad, GyroCompensatorConfig{}.estimator.forgetting,
                    LockinModelShape{kMaxLockinHarmonics, true});
  // Vertex phases spread by the golden ratio (as a dithered gyro's are, near enough), the
  // steps of the first-order term.
  std::vector<double> phase_rad(kTurnarounds);
  std::vector<double> step_rad(kTurnarounds);
  constexpr double kGolden = 0.6180339887498949;
  for (std::size_t i = 0; i < kTurnarounds; ++i) {
    phase_rad[i] = kTwoPi * std::fmod(static_cast<double>(i) * kGolden, 1.0);
    const auto x = LockinModel::first_order_regressors(phase_rad[i], kCurvature_rad_per_s2, i % 2 == 0);
    step_rad[i] = -kTwoPi * kK_fringes_per_rad * kLockin_rad_per_s * x[0];
  }
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const LockinRegressors x = model.regressors(phase_rad[i], kCurvature_rad_per_s2, i % 2 == 0);
    sum += model.predict(x);
    model.update(x, step_rad[i]);
    i = (i + 1) % kTurnarounds;
  }
  benchmark::DoNotOptimize(sum);
  state.SetLabel("per turnaround");
}

/// The turnaround windows the compensator fitted over the recording, kept.
struct CapturedWindow {
  TurnaroundWindow w;
  std::vector<Crossing> before;
  std::vector<Crossing> after;
};

class WindowCapture : public WindowSink {
 public:
  void on_window(std::size_t /*gyro*/, const TurnaroundWindow& w, std::uint32_t /*reversals*/,
                 std::uint64_t /*segment*/) override {
    CapturedWindow c{w, {w.before.begin(), w.before.end()}, {w.after.begin(), w.after.end()}};
    windows.push_back(std::move(c));
  }
  std::vector<CapturedWindow> windows;
};

const std::vector<CapturedWindow>& captured_windows() {
  static const std::vector<CapturedWindow> windows = [] {
    const Recording& rec = recording();
    GyroCompensatorConfig g;
    g.k_fringes_per_rad = rec.k;
    Compensator comp(rec.info.channels, rec.info.clock, {g});
    WindowCapture capture;
    comp.set_window_sink(&capture);
    std::vector<TurnaroundRecord> turns;
    std::vector<AngleSample> angles;
    for (const EventBlock& b : rec.blocks) {
      comp.process(b);
      comp.take(turns, angles);
    }
    for (CapturedWindow& c : capture.windows) {
      c.w.before = c.before;
      c.w.after = c.after;
    }
    return std::move(capture.windows);
  }();
  return windows;
}

/// The joint fit alone (default skip and fit), per turnaround, over the recording's windows:
/// what every estimator but the paper's pays once per turnaround.
void BM_JointFit(benchmark::State& state) {
  const std::vector<CapturedWindow>& windows = captured_windows();
  const EstimatorSettings es;
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    sum += fit_joint(windows[i].w, es.skip, es.fit).step_rad;
    i = (i + 1) % windows.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetLabel("per turnaround, " + std::to_string(windows.size()) + " windows");
}

/// One factorisation of a K×K normal-equations matrix and one solve with it, alone: the
/// serial core of every joint fit (6 unknowns in its first pass, 10 in its second) and of
/// the bank's filters (2 to 12). At these sizes each column of the factor waits on the one
/// before it (a division, then dot products), so this is a latency, not a throughput: the
/// floor below which no arrangement of the rest of a turnaround's work can go.
template <int K>
void BM_FixedCholesky(benchmark::State& state) {
  using Matrix = Eigen::Matrix<double, K, K>;
  using Vector = Eigen::Matrix<double, K, 1>;
  constexpr std::size_t kSystems = 64;
  constexpr int kRowsPerUnknown = 2;
  // Gram matrices of random rows, as a fit's are (symmetric positive definite).
  std::vector<Matrix> systems(kSystems);
  std::vector<Vector> rhs(kSystems);
  std::srand(1);
  for (std::size_t n = 0; n < kSystems; ++n) {
    const Eigen::Matrix<double, Eigen::Dynamic, K> rows = Eigen::Matrix<double, Eigen::Dynamic, K>::Random(kRowsPerUnknown * K, K);
    systems[n] = rows.transpose() * rows;
    rhs[n] = Vector::Random();
  }
  std::size_t n = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const FixedCholesky<K> llt(systems[n]);
    sum += llt.solve(rhs[n])(0);
    n = (n + 1) % kSystems;
  }
  benchmark::DoNotOptimize(sum);
  state.SetLabel("factor and solve");
}

/// The edge fit's block sums (CarrierMoments): 63 sums of a full block of 64 rows, the fit's
/// costliest loop, on each path (0: portable, SSE2; 1: AVX2, where the CPU has it). Per row,
/// the figure to set against a window's ≈ 1 200 rows.
void BM_CarrierMomentsBlock(benchmark::State& state) {
  const bool avx2 = state.range(0) == 1;
  if (avx2 && !carrier_moments_kernel::avx2_available()) {
    state.SkipWithError("this CPU has no AVX2");
    return;
  }
  constexpr int kRows = CarrierMoments::kBlockRows;
  std::vector<double> block(static_cast<std::size_t>(kRows) * CarrierMoments::kColumns);
  std::srand(3);
  for (double& v : block) v = static_cast<double>(std::rand()) / RAND_MAX - 0.5;
  CarrierMoments::Sums out;
  for (auto _ : state) {
    (avx2 ? carrier_moments_kernel::sums_avx2 : carrier_moments_kernel::sums_portable)(block.data(), kRows, out.v.data());
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
  }
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()) * kRows, benchmark::Counter::kIsRate);
  state.SetLabel(avx2 ? "AVX2" : "portable");
}

/// The joint fit's linear algebra alone, in its order: the first pass's 6-unknown factorisation
/// and solve, the second pass's 10-unknown one and solve, the refactor of its last two columns
/// for the offsets' prior, the solve after it and the step's variance (estimator.cpp).
void BM_JointFitSolves(benchmark::State& state) {
  constexpr int kFirst = 6;
  constexpr int kSecond = 10;
  constexpr int kOffset = 8;  // the offsets' two columns, last
  constexpr std::size_t kSystems = 64;
  using Second = Eigen::Matrix<double, kSecond, kSecond>;
  using SecondVector = Eigen::Matrix<double, kSecond, 1>;
  std::vector<Second> systems(kSystems);
  std::vector<SecondVector> rhs(kSystems);
  std::srand(2);
  for (std::size_t n = 0; n < kSystems; ++n) {
    const Eigen::Matrix<double, Eigen::Dynamic, kSecond> rows = Eigen::Matrix<double, Eigen::Dynamic, kSecond>::Random(2 * kSecond, kSecond);
    systems[n] = rows.transpose() * rows;
    rhs[n] = SecondVector::Random();
  }
  SecondVector step = SecondVector::Zero();
  step(kFirst - 1) = 1.0;
  std::size_t n = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const FixedCholesky<kFirst> first(systems[n].topLeftCorner<kFirst, kFirst>().eval());
    sum += first.solve(rhs[n].head<kFirst>().eval())(0);
    FixedCholesky<kSecond> second(systems[n]);
    sum += second.solve(rhs[n])(0);
    Second with_prior = systems[n];
    with_prior(kOffset, kOffset) += 1.0;
    with_prior(kOffset + 1, kOffset + 1) += 1.0;
    second.recompute_trailing(with_prior, kOffset);
    sum += second.solve(rhs[n])(0) + second.inverse_quadratic(step);
    n = (n + 1) % kSystems;
  }
  benchmark::DoNotOptimize(sum);
  state.SetLabel("per turnaround");
}

}  // namespace

BENCHMARK(BM_LockinBank);
BENCHMARK(BM_JointFitSolves);
BENCHMARK(BM_FixedCholesky<2>);
BENCHMARK(BM_FixedCholesky<4>);
BENCHMARK(BM_FixedCholesky<6>);
BENCHMARK(BM_FixedCholesky<10>);
BENCHMARK(BM_FixedCholesky<12>);
BENCHMARK(BM_JointFit);
BENCHMARK(BM_CarrierMomentsBlock)->Arg(0)->Arg(1);
BENCHMARK(BM_ReadEvents)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
constexpr int kPickoff = static_cast<int>(AngleSource::pickoff);
constexpr int kEdges = static_cast<int>(AngleSource::edges);
BENCHMARK(BM_Compensate)
    ->Args({static_cast<int>(EstimatorKind::none), kPickoff, 1})
    ->Args({static_cast<int>(EstimatorKind::paper), kPickoff, 1})
    ->Args({static_cast<int>(EstimatorKind::joint), kPickoff, 1})
    ->Args({static_cast<int>(EstimatorKind::model), kPickoff, 1})
    ->Args({static_cast<int>(EstimatorKind::model), kEdges, 1})
    ->Args({static_cast<int>(EstimatorKind::model), kPickoff, 3})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(BM_CompensateFromEdgeFits)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
