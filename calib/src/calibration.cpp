// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/calibration.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "rlgc/core/units.hpp"

namespace rlgc::calib {
namespace {

/// Memory the window sweep may hold in refitted turnarounds at once (all windows of a group).
constexpr std::size_t kSweepFitsBudget_bytes = std::size_t{256} << 20;
/// Turnarounds per job of the refit: small enough to share out evenly, large enough that
/// handing them out costs nothing.
constexpr std::size_t kSweepFitBlock_turnarounds = 4096;
/// How far below the defaults a test figure may be before it is flagged (standard errors).
constexpr double kWorseBy_se = 2.0;
/// A dither frequency this far (relative) from the nominal one is worth saying.
constexpr double kDitherOffNominal = 0.005;
/// Failed fits above this fraction are worth saying.
constexpr double kFailedFitsFlag = 0.01;
/// Ω_L and β must agree within this many combined standard deviations (--check).
constexpr double kCheckSigma = 3.0;
/// --check: relative uncertainty assumed for a profile value that carries none.
constexpr double kCheckDefaultRelSigma = 0.05;
/// A part whose model starts young (--check, and a held-out part that learns afresh) is scored
/// after the model's first memory when at least this fraction of the part remains.
constexpr double kSteadyMinFraction = 0.5;

/// Where the score of a part whose model starts from scratch begins: after its first memory
/// (its estimate is then as good as it gets; an hours-long session is that steady state), or
/// at the part's start when that would leave too little of it.
double steady_from_s(TimeRange part, const Candidate& c, double dither_freq_hz) {
  const double memory_s = c.memory_turnarounds() / (2.0 * dither_freq_hz);
  return part.length_s() > kSteadyMinFraction * part.length_s() + memory_s ? part.from_s + memory_s : part.from_s;
}

std::vector<std::string> split(std::string_view text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(sep, start), text.size());
    out.emplace_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

int parse_int(const std::string& s, const std::string& key) {
  int v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size()) {
    throw std::invalid_argument(fmt::format("grid: {} needs whole numbers (got '{}')", key, s));
  }
  return v;
}

/// "0-4" or "1+3+5" or "7".
std::vector<int> parse_ints(const std::string& value, const std::string& key) {
  std::vector<int> out;
  for (const std::string& item : split(value, '+')) {
    const auto dash = item.find('-', 1);
    if (dash != std::string::npos) {
      const int lo = parse_int(item.substr(0, dash), key);
      const int hi = parse_int(item.substr(dash + 1), key);
      if (hi < lo) throw std::invalid_argument(fmt::format("grid: {}={} is an empty range", key, item));
      for (int v = lo; v <= hi; ++v) out.push_back(v);
    } else {
      out.push_back(parse_int(item, key));
    }
  }
  return out;
}

bool is_model(EstimatorKind k) { return k == EstimatorKind::model; }

/// The parts of the data each score uses.
struct Plan {
  std::vector<TimeRange> train;  // per recording
  std::vector<TimeRange> test;   // per recording
  bool leave_one_out = false;
  double gap_s = 0.0;
  /// The held-out parts start from what training learned, as a session starts from the
  /// profile; not when β drifts, as a session then learns afresh (GyroProfile's lock-in).
  bool warm_test = true;
};

/// One window of the sweep: its rows (one per kind) and, with several recordings, every
/// recording's own training and test scores (for the folds).
struct WindowResult {
  std::vector<ConfigResult> rows;
  std::vector<std::vector<Score>> train_by_recording;  // [kind][recording]
  std::vector<std::vector<Score>> test_by_recording;
  /// The widest window's job also identifies the gyro (per recording) and its dither.
  std::vector<LockinEstimate> lockins;
  std::optional<DitherEstimate> dither;
};

bool worse(const Score& test, const Score& train) {
  if (!test.ok || !train.ok) return false;
  const double se = std::hypot(test.arw.standard_error, train.arw.standard_error);
  return test.arw.arw > train.arw.arw + kWorseBy_se * se;
}

/// Scores one candidate on every recording of the plan with the fits given.
ConfigResult score(std::span<const GyroCapture* const> recs, std::span<const WindowFits> fits, const Candidate& c,
                   const Plan& plan, std::vector<Score>* train_each, std::vector<Score>* test_each) {
  ConfigResult r;
  r.candidate = c;
  std::vector<Score> train;
  std::vector<Score> test;
  for (std::size_t i = 0; i < recs.size(); ++i) train.push_back(evaluate(*recs[i], fits[i], c, plan.train[i]));
  for (std::size_t i = 0; i < recs.size(); ++i) {
    // The held-out part starts the model from what training learned: of the same
    // recording, or (leaving one out) of the next one.
    const Score& trained = train[plan.leave_one_out ? (i + 1) % recs.size() : i];
    if (plan.warm_test) {
      test.push_back(evaluate(*recs[i], fits[i], c, plan.test[i], trained.learned));
    } else {
      // Learning afresh, as a session with this profile will: its steady state is the score
      // (the young model's first memory, a third of a 35-s test part at forgetting 0.9999,
      // read 4.39e-05 deg/√h against training's 3.57e-05 and flagged the gyro as changed).
      test.push_back(evaluate(*recs[i], fits[i], c, plan.test[i], std::nullopt,
                              steady_from_s(plan.test[i], c, recs[i]->dither_freq_hz)));
    }
  }
  r.train = combine(train);
  r.test = combine(test);
  r.test_worse = worse(r.test, r.train);
  if (train_each != nullptr) *train_each = std::move(train);
  if (test_each != nullptr) *test_each = std::move(test);
  return r;
}

/// Whether β drifts significantly over any recording's training part, by the current
/// window's fits (the paper's fit has no vertex phase: the joint fit of its window then).
bool beta_drifts_in_training(std::span<const GyroCapture* const> recs, const Candidate& current, const Plan& plan) {
  Candidate c = current;
  if (c.kind == EstimatorKind::paper) c.kind = EstimatorKind::joint;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const LockinEstimate e = identify_lockin(*recs[i], fit_window(*recs[i], c), plan.train[i]);
    if (e.ok && e.beta_drifts()) return true;
  }
  return false;
}

/// Every recording refitted with `c`, into this thread's reused buffers.
const std::vector<WindowFits>& fits_for(std::span<const GyroCapture* const> recs, const Candidate& c) {
  thread_local std::vector<WindowFits> out;
  out.resize(recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) fit_window(*recs[i], c, out[i]);
  return out;
}

/// Runs job(i) for i in [0, n) on `jobs` threads; stops handing out work once `stop` is set.
template <typename Job>
void parallel_for(std::size_t n, unsigned jobs, const std::atomic<bool>* stop, Job job) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      if (stop != nullptr && stop->load()) return;
      job(i);
    }
  };
  std::vector<std::thread> helpers;
  for (unsigned j = 1; j < std::max(1U, jobs); ++j) helpers.emplace_back(worker);
  worker();
  for (std::thread& t : helpers) t.join();
}

/// fits[k][i]: recording i refitted with candidate k, each recording's turnarounds in
/// blocks shared between the threads (each block writes only its own turnarounds' fits).
void fit_in_blocks(std::span<const GyroCapture* const> recs, std::span<const Candidate> cands,
                   std::vector<std::vector<WindowFits>>& fits, unsigned jobs, const std::atomic<bool>* stop) {
  std::vector<std::pair<std::size_t, std::size_t>> blocks;  // (recording, first turnaround)
  for (std::size_t i = 0; i < recs.size(); ++i) {
    for (std::size_t k = 0; k < cands.size(); ++k) start_fits(*recs[i], cands[k], fits[k][i]);
    for (std::size_t t = 0; t < recs[i]->turns.size(); t += kSweepFitBlock_turnarounds) blocks.emplace_back(i, t);
  }
  parallel_for(blocks.size(), jobs, stop, [&](std::size_t b) {
    const auto [i, t] = blocks[b];
    std::vector<WindowFits*> out;  // this recording's fits of each candidate
    for (std::size_t k = 0; k < cands.size(); ++k) out.push_back(&fits[k][i]);
    fit_windows(*recs[i], cands, out, t, t + kSweepFitBlock_turnarounds);
  });
}

Plan make_plan(std::span<const GyroCapture* const> recs, const CalibrationOptions& o, double gap_s) {
  Plan p;
  if (recs.size() == 1) {
    const TimeRange e = recs[0]->extent();
    const double split_s = e.from_s + o.train_fraction * e.length_s();
    p.train.push_back(TimeRange{e.from_s, split_s});
    p.test.push_back(TimeRange{split_s + gap_s, e.to_s});
    p.gap_s = gap_s;
  } else {
    p.leave_one_out = true;
    for (const GyroCapture* r : recs) {
      p.train.push_back(r->extent());
      p.test.push_back(r->extent());
    }
  }
  return p;
}

LockinEstimate combine_lockin(const std::vector<LockinEstimate>& all) {
  const auto usable = [](const LockinEstimate& e) {
    return e.ok && e.lockin_sigma_rad_per_s > 0.0 && e.beta_sigma_rad > 0.0;
  };
  LockinEstimate best;
  for (const LockinEstimate& e : all) {
    if (usable(e) && (!best.ok || e.turnarounds > best.turnarounds)) best = e;  // its blocks show the drift
  }
  if (!best.ok || all.size() == 1) return best;
  double w_l = 0.0, s_l = 0.0, w_b = 0.0, s_b = 0.0;
  std::size_t n = 0;
  for (const LockinEstimate& e : all) {
    if (!usable(e)) continue;
    const double wl = 1.0 / (e.lockin_sigma_rad_per_s * e.lockin_sigma_rad_per_s);
    const double wb = 1.0 / (e.beta_sigma_rad * e.beta_sigma_rad);
    w_l += wl;
    s_l += wl * e.lockin_rad_per_s;
    w_b += wb;
    s_b += wb * std::remainder(e.beta_rad - best.beta_rad, kTwoPi);  // about one of them: no wrap at ±π
    n += e.turnarounds;
  }
  best.lockin_rad_per_s = s_l / w_l;
  best.lockin_sigma_rad_per_s = 1.0 / std::sqrt(w_l);
  // A drifting β has no common value across recordings: it stays the longest one's, at its end.
  if (!best.beta_turned) {
    best.beta_rad = std::remainder(best.beta_rad + s_b / w_b, kTwoPi);
    best.beta_sigma_rad = 1.0 / std::sqrt(w_b);
  }
  best.turnarounds = n;
  return best;
}

}  // namespace

Grid Grid::parse(std::string_view text) {
  Grid g;
  if (text.empty()) return g;
  // Items are comma-separated key=value; a value's own list uses '+'.
  for (const std::string& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument(fmt::format("grid: '{}' is not key=value", item));
    const std::string key = item.substr(0, eq);
    const std::string value = item.substr(eq + 1);
    if (key == "skip") {
      g.skips = parse_ints(value, key);
    } else if (key == "fit") {
      g.fits = parse_ints(value, key);
    } else if (key == "estimator") {
      g.kinds.clear();
      for (const std::string& name : split(value, '+')) {
        const auto kind = parse_estimator(name);
        if (!kind || (*kind != EstimatorKind::joint && *kind != EstimatorKind::model)) {
          throw std::invalid_argument(fmt::format(
              "grid: estimator={} — the sweep refits joint windows: joint and model (got '{}')", value, name));
        }
        g.kinds.push_back(*kind);
      }
    } else if (key == "forgetting") {
      g.forgettings.clear();
      for (const std::string& v : split(value, '+')) {
        try {
          std::size_t used = 0;
          g.forgettings.push_back(std::stod(v, &used));
          if (used != v.size()) throw std::invalid_argument(v);
        } catch (const std::exception&) {
          throw std::invalid_argument(fmt::format("grid: forgetting needs numbers (got '{}')", v));
        }
      }
    } else {
      throw std::invalid_argument(
          fmt::format("grid: unknown key '{}' (the keys are skip, fit, estimator, forgetting)", key));
    }
  }
  if (const std::string why = g.validate(); !why.empty()) throw std::invalid_argument(why);
  return g;
}

std::string Grid::validate() const {
  if (kinds.empty() || skips.empty() || fits.empty()) return "grid: estimator, skip and fit must each have a value";
  for (const int s : skips) {
    if (s < 0) return fmt::format("grid: skip must be >= 0 crossings (got {})", s);
  }
  for (const int f : fits) {
    if (f < kMinJointFitCrossings) {
      return fmt::format("grid: fit must be >= {} crossings per side (got {}): the joint fit has 7 unknowns", kMinJointFitCrossings, f);
    }
  }
  if (max_window() > 100) return fmt::format("grid: skip + fit must be <= 100 crossings per side (got {})", max_window());
  for (const double l : forgettings) {
    if (!(l > 0.9 && l <= 1.0)) return fmt::format("grid: forgetting must be in (0.9, 1] (got {})", l);
  }
  return {};
}

std::string Grid::describe() const {
  std::vector<std::string> k;
  for (const EstimatorKind e : kinds) k.emplace_back(to_string(e));
  return fmt::format("estimator {} × skip {} × fit {}{}", fmt::join(k, "+"), fmt::join(skips, "+"), fmt::join(fits, "+"),
                     forgettings.empty() ? "" : fmt::format(", then forgetting {} on the best window", fmt::join(forgettings, "+")));
}

int Grid::max_window() const {
  return (skips.empty() ? 0 : *std::max_element(skips.begin(), skips.end())) +
         (fits.empty() ? 0 : *std::max_element(fits.begin(), fits.end()));
}

Candidate candidate_of(const GyroProfile& p) {
  const EstimatorSettings s = p.effective_estimator();
  return Candidate{s.kind,         s.skip,
                   s.fit,          s.forgetting,
                   s.model_warmup, s.paper_points,
                   s.paper_zero_crossings_only, s.harmonics,
                   s.adaptive_memory, s.consistency_check};
}

CalibrationReport calibrate(std::span<const GyroCapture* const> recs, const CalibrationOptions& o,
                            const CalibrationProgress& progress, const std::atomic<bool>* stop) {
  if (const std::string why = o.grid.validate(); !why.empty()) throw std::invalid_argument(why);
  if (recs.empty()) throw std::invalid_argument("no recording to calibrate from");
  if (!(o.train_fraction > 0.0 && o.train_fraction < 1.0)) {
    throw std::invalid_argument(fmt::format("train must be in (0, 1) (got {})", o.train_fraction));
  }
  CalibrationReport rep;
  rep.serial = recs[0]->serial;
  for (const GyroCapture* r : recs) {
    rep.recordings.push_back(r->recording);
    if (r->angles.size() < 8) {
      throw std::invalid_argument(fmt::format(
          "{}: gyro {} has no dither-free angle samples: calibration scores by the Allan ARW of the angle, "
          "which needs the dither pick-off channel",
          r->recording, r->serial));
    }
  }
  // The gap between training and test: the longest memory of any model swept (s).
  double memory_turns = o.baseline.memory_turnarounds();
  if (std::find(o.grid.kinds.begin(), o.grid.kinds.end(), EstimatorKind::model) != o.grid.kinds.end()) {
    for (const double l : o.grid.forgettings) {
      memory_turns = std::max(memory_turns, Candidate{EstimatorKind::model, 0, 2, l}.memory_turnarounds());
    }
    memory_turns = std::max(memory_turns, Candidate{EstimatorKind::model, 0, 2, o.baseline.forgetting}.memory_turnarounds());
  }
  const double gap_s = memory_turns / (2.0 * recs[0]->dither_freq_hz);
  Plan plan = make_plan(recs, o, gap_s);
  plan.warm_test = !beta_drifts_in_training(recs, o.baseline, plan);
  // Enough data to rank windows, in training and in test.
  const double need_s = minimum_data_s(recs[0]->angle_rate_hz());
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const double have_train = plan.train[i].length_s();
    const double have_test = plan.test[i].length_s();
    if (have_train < need_s || have_test < need_s) {
      const double total = recs[i]->extent().length_s();
      throw std::invalid_argument(
          plan.leave_one_out
              ? fmt::format("{}: {:.1f} s of data; calibration needs at least {:.0f} s per recording (the Allan "
                            "deviation at 1 s then has ±10 % uncertainty, the least that ranks windows)",
                            recs[i]->recording, total, need_s)
              : fmt::format("{}: {:.1f} s of data give {:.1f} s to train and {:.1f} s to test (after a {:.1f} s gap, "
                            "the model's memory); calibration needs at least {:.0f} s of each (the Allan deviation "
                            "at 1 s then has ±10 % uncertainty, the least that ranks windows): record at least "
                            "{:.0f} s",
                            recs[i]->recording, total, std::max(have_train, 0.0), std::max(have_test, 0.0), gap_s,
                            need_s,
                            std::ceil(std::max(need_s / o.train_fraction, (need_s + gap_s) / (1.0 - o.train_fraction)))));
    }
    rep.train_s += have_train;
    rep.test_s += have_test;
  }
  rep.gap_s = plan.gap_s;
  rep.method = plan.leave_one_out
                   ? fmt::format("leave one recording out ({} recordings)", recs.size())
                   : fmt::format("first {:.0f} % to train, the rest after a {:.1f} s gap to test", 100.0 * o.train_fraction,
                                 gap_s);

  // 1. The window sweep: each window is refitted once; joint and model share its fits. One
  //    more job scores the current settings (unless they are a window of the grid) and the
  //    uncompensated angle, so that little is left to do after the sweep.
  std::vector<std::pair<int, int>> windows;
  for (const int s : o.grid.skips) {
    for (const int f : o.grid.fits) windows.emplace_back(s, f);
  }
  const bool model_swept = std::find(o.grid.kinds.begin(), o.grid.kinds.end(), EstimatorKind::model) != o.grid.kinds.end();
  const int widest_skip = *std::max_element(o.grid.skips.begin(), o.grid.skips.end());
  const int widest_fit = *std::max_element(o.grid.fits.begin(), o.grid.fits.end());
  const bool baseline_in_grid =
      (o.baseline.kind == EstimatorKind::joint || o.baseline.kind == EstimatorKind::model) &&
      std::find(o.grid.kinds.begin(), o.grid.kinds.end(), o.baseline.kind) != o.grid.kinds.end() &&
      std::find(windows.begin(), windows.end(), std::pair{o.baseline.skip, o.baseline.fit}) != windows.end();
  rep.windows_total = windows.size();
  std::vector<std::optional<WindowResult>> results(windows.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  // Windows are refitted a group at a time, every turnaround's fit terms computed once for
  // the whole group (most of a fit's cost), then each window of the group is scored; the
  // group is as large as the memory budget for its fits allows.
  std::size_t turns = 0;
  for (const GyroCapture* r : recs) turns += r->turns.size();
  const std::size_t group = std::clamp<std::size_t>(kSweepFitsBudget_bytes / std::max<std::size_t>(turns * sizeof(StepFit), 1),
                                                    1, windows.size());
  std::vector<std::vector<WindowFits>> group_fits(group, std::vector<WindowFits>(recs.size()));  // [window][recording]
  auto score_window = [&](std::size_t w, const std::vector<WindowFits>& window_fits) {
    Candidate c = o.baseline;
    c.kind = EstimatorKind::joint;
    c.skip = windows[w].first;
    c.fit = windows[w].second;
    WindowResult r;
    for (const EstimatorKind kind : o.grid.kinds) {
      c.kind = kind;
      r.train_by_recording.emplace_back();
      r.test_by_recording.emplace_back();
      r.rows.push_back(score(recs, window_fits, c, plan, &r.train_by_recording.back(), &r.test_by_recording.back()));
    }
    // Ω_L, β and the dither from the widest window, on the training parts: its vertex phase
    // and curvature are the best the grid fits (the identification itself reads the whole
    // steps off the dither-free angle, docs/calibration.md).
    if (c.skip == widest_skip && c.fit == widest_fit) {
      for (std::size_t i = 0; i < recs.size(); ++i) {
        r.lockins.push_back(identify_lockin(*recs[i], window_fits[i], plan.train[i]));
      }
      r.dither = measure_dither(*recs[0], window_fits[0], plan.train[0]);
    }
    results[w] = std::move(r);
    const std::lock_guard lock(progress_mutex);
    ++done;
    if (progress) progress(done, rep.windows_total);
  };
  for (std::size_t g0 = 0; g0 < windows.size() && !(stop != nullptr && stop->load()); g0 += group) {
    const std::size_t g1 = std::min(g0 + group, windows.size());
    std::vector<Candidate> cands;
    for (std::size_t w = g0; w < g1; ++w) {
      Candidate c = o.baseline;
      c.kind = EstimatorKind::joint;
      c.skip = windows[w].first;
      c.fit = windows[w].second;
      cands.push_back(c);
    }
    fit_in_blocks(recs, cands, group_fits, o.jobs, stop);
    // Score: one window per job; the first group also scores the current settings (unless
    // they are a window of the grid) and the uncompensated angle.
    const std::size_t extra = g0 == 0 ? 1 : 0;
    parallel_for(g1 - g0 + extra, o.jobs, stop, [&](std::size_t j) {
      if (j == g1 - g0) {
        if (!baseline_in_grid) rep.baseline = score(recs, fits_for(recs, o.baseline), o.baseline, plan, nullptr, nullptr);
        std::vector<Score> tr, te;
        for (std::size_t i = 0; i < recs.size(); ++i) {
          tr.push_back(evaluate_uncompensated(*recs[i], plan.train[i]));
          te.push_back(evaluate_uncompensated(*recs[i], plan.test[i]));
        }
        rep.uncompensated_train = combine(tr);
        rep.uncompensated_test = combine(te);
        return;
      }
      score_window(g0 + j, group_fits[j]);
    });
  }
  group_fits = {};  // the forgetting stage below refits one window on its own
  for (std::size_t w = 0; w < results.size(); ++w) {
    if (!results[w]) continue;
    ++rep.windows_done;
    for (const ConfigResult& row : results[w]->rows) {
      rep.rows.push_back(row);
      if (baseline_in_grid && row.candidate == o.baseline) rep.baseline = row;
    }
    if (!results[w]->lockins.empty()) {
      rep.lockin = combine_lockin(results[w]->lockins);
      if (results[w]->dither) rep.dither = *results[w]->dither;
    }
  }
  if (rep.windows_done < windows.size()) return rep;  // stopped

  // 2. The choice, on training data only.
  auto choose = [&](std::span<const ConfigResult> rows) {
    std::vector<Candidate> cands;
    std::vector<Score> scores;
    for (const ConfigResult& r : rows) {
      cands.push_back(r.candidate);
      scores.push_back(r.train);
    }
    return select_one_standard_error(cands, scores, o.baseline);
  };
  std::size_t chosen = choose(rep.rows);
  if (chosen >= rep.rows.size()) {
    rep.flags.push_back("no setting could be scored: " + rep.rows.front().train.why_not);
    rep.complete = true;
    return rep;
  }
  // 3. The model's forgetting factor on the chosen window (refitted once; its factors side by
  //    side).
  if (model_swept && is_model(rep.rows[chosen].candidate.kind) && !o.grid.forgettings.empty()) {
    const Candidate base = rep.rows[chosen].candidate;
    std::vector<std::vector<WindowFits>> base_fits(1, std::vector<WindowFits>(recs.size()));
    fit_in_blocks(recs, std::span<const Candidate>(&base, 1), base_fits, o.jobs, stop);
    const std::vector<WindowFits>& fits = base_fits[0];
    std::vector<std::optional<ConfigResult>> extra(o.grid.forgettings.size());
    parallel_for(o.grid.forgettings.size(), o.jobs, stop, [&](std::size_t i) {
      Candidate c = base;
      c.forgetting = o.grid.forgettings[i];
      if (c.forgetting != base.forgetting) extra[i] = score(recs, fits, c, plan, nullptr, nullptr);
    });
    if (stop != nullptr && stop->load()) return rep;
    std::vector<ConfigResult> same_window{rep.rows[chosen]};
    std::vector<std::size_t> index_of{chosen};
    for (const auto& row : extra) {
      if (!row) continue;
      rep.rows.push_back(*row);
      same_window.push_back(*row);
      index_of.push_back(rep.rows.size() - 1);
    }
    chosen = index_of[choose(same_window)];
  }
  rep.chosen = chosen;
  const ConfigResult& best = rep.rows[chosen];

  // 4. Each recording held out once (several recordings): chosen on the others.
  if (plan.leave_one_out) {
    for (std::size_t held = 0; held < recs.size(); ++held) {
      std::vector<ConfigResult> rows;
      std::vector<std::size_t> where;
      for (std::size_t w = 0; w < results.size(); ++w) {
        for (std::size_t k = 0; k < o.grid.kinds.size(); ++k) {
          std::vector<Score> others;
          for (std::size_t i = 0; i < recs.size(); ++i) {
            if (i != held) others.push_back(results[w]->train_by_recording[k][i]);
          }
          ConfigResult r = results[w]->rows[k];
          r.train = combine(others);
          rows.push_back(r);
          where.push_back(w * o.grid.kinds.size() + k);
        }
      }
      const std::size_t pick = choose(rows);
      Fold f;
      f.held_out = recs[held]->recording;
      f.chosen = where[pick];
      f.test = results[where[pick] / o.grid.kinds.size()]->test_by_recording[where[pick] % o.grid.kinds.size()][held];
      rep.folds.push_back(f);
    }
  }

  // 6. What deserves a look.
  if (!best.train.ok && best.train.arw.below_resolution) {
    rep.flags.push_back(fmt::format("the chosen setting's walk is below what the training data resolve (< {:.3g} deg/√h, "
                                    "95 %), under every resolved setting's: it is chosen on that bound, and the "
                                    "settings below it are not ranked (a longer record resolves them)",
                                    rad_per_rt_s_to_deg_per_rt_h(best.train.arw.upper)));
  }
  if (best.test_worse) {
    rep.flags.push_back(fmt::format("the chosen setting's test ARW ({:.3g} deg/√h) is worse than its training ARW "
                                    "({:.3g}) by more than two standard errors: the gyro changed between the two "
                                    "parts, or the setting is fitted to noise",
                                    rad_per_rt_s_to_deg_per_rt_h(best.test.arw.arw),
                                    rad_per_rt_s_to_deg_per_rt_h(best.train.arw.arw)));
  }
  if (worse(best.test, rep.baseline.test) && rep.baseline.test.ok) {
    rep.flags.push_back(fmt::format("on held-out data the chosen setting ({:.3g} deg/√h) is worse than the current "
                                    "one, {} ({:.3g}): keep the current profile",
                                    rad_per_rt_s_to_deg_per_rt_h(best.test.arw.arw), rep.baseline.candidate.label(),
                                    rad_per_rt_s_to_deg_per_rt_h(rep.baseline.test.arw.arw)));
  }
  if (best.train.turnarounds > 0 &&
      static_cast<double>(best.train.failed_fits) > kFailedFitsFlag * static_cast<double>(best.train.turnarounds)) {
    rep.flags.push_back(fmt::format("{} of {} turnaround fits failed with the chosen window", best.train.failed_fits,
                                    best.train.turnarounds));
  }
  if (rep.lockin.ok && rep.lockin.lockin_drifts()) {
    rep.flags.push_back(fmt::format("Ω_L drifts by {:+.1f} % per hour (±{:.1f}): the model's memory should follow it",
                                    100.0 * rep.lockin.lockin_drift_per_h, 100.0 * rep.lockin.lockin_drift_sigma_per_h));
  }
  if (rep.lockin.ok && rep.lockin.beta_drifts()) {
    rep.flags.push_back(fmt::format("β drifts by {:+.3f} rad per hour (±{:.3f})", rep.lockin.beta_drift_rad_per_h,
                                    rep.lockin.beta_drift_sigma_rad_per_h));
  }
  if (rep.dither.ok && std::abs(rep.dither.freq_hz / recs[0]->dither_freq_hz - 1.0) > kDitherOffNominal) {
    rep.flags.push_back(fmt::format("the dither runs at {:.3f} Hz, not the nominal {:g} Hz", rep.dither.freq_hz,
                                    recs[0]->dither_freq_hz));
  }
  rep.complete = true;
  return rep;
}

GyroProfile calibrated_profile(const GyroProfile& base, const CalibrationReport& r, const std::string& date_utc,
                               const std::string& software) {
  GyroProfile p = base;
  const ConfigResult& best = r.rows.at(r.chosen.value());
  const Candidate& c = best.candidate;
  p.estimator.kind = c.kind;
  p.estimator.skip = c.skip;
  p.estimator.fit = c.fit;
  p.estimator.forgetting = c.forgetting;
  p.estimator.warmup = c.warmup;
  p.estimator.harmonics = c.harmonics;
  p.estimator.adaptive_memory = c.adaptive_memory;
  p.estimator.consistency_check = c.consistency_check;
  if (r.lockin.ok) {
    p.lockin.rate_deg_per_s = rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s);
    p.lockin.rate_sigma_deg_per_s = rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s);
    p.lockin.beta_rad = r.lockin.beta_rad;
    p.lockin.beta_sigma_rad = r.lockin.beta_sigma_rad;
    if (r.lockin.beta_drift_sigma_rad_per_h > 0.0) {
      p.lockin.beta_drift_rad_per_h = r.lockin.beta_drift_rad_per_h;
      p.lockin.beta_drift_sigma_rad_per_h = r.lockin.beta_drift_sigma_rad_per_h;
    }
  }
  p.calibration = CalibrationSection{};
  p.calibration.date_utc = date_utc;
  p.calibration.software = software;
  p.calibration.method = "rlgc calibrate: " + r.method + "; chosen on training data by the one-standard-error rule";
  p.calibration.recordings = r.recordings;
  p.calibration.train_fraction = r.folds.empty() ? std::optional<double>(r.train_s / (r.train_s + r.test_s + r.gap_s))
                                                 : std::nullopt;
  p.calibration.data_s = r.train_s + r.test_s;
  p.quality = QualitySection{};
  auto deg_rth = [](double v) { return rad_per_rt_s_to_deg_per_rt_h(v); };
  if (best.train.ok) p.quality.arw_train_deg_rth = deg_rth(best.train.arw.arw);
  const Score& held = best.test;
  if (held.ok) {
    p.quality.arw_test_deg_rth = deg_rth(held.arw.arw);
    p.quality.arw_test_lo_deg_rth = deg_rth(held.arw.lo);
    p.quality.arw_test_hi_deg_rth = deg_rth(held.arw.hi);
  }
  if (r.uncompensated_test.ok) p.quality.arw_uncompensated_deg_rth = deg_rth(r.uncompensated_test.arw.arw);
  if (r.dither.ok) {
    p.quality.dither_freq_measured_hz = r.dither.freq_hz;
    p.quality.dither_peak_rate_measured_deg_per_s = rad_per_s_to_deg_per_s(r.dither.peak_rate_rad_per_s);
  }
  return p;
}

CheckResult check_profile(const GyroProfile& profile, const GyroCapture& capture) {
  CheckResult r;
  const Candidate c = candidate_of(profile);
  const WindowFits fits = fit_window(capture, c);
  const TimeRange all = capture.extent();
  // The ARW is compared on the part after the model's first memory, as the profile's was
  // measured after training (or, learning afresh, after the held-out part's first memory):
  // the young model's first seconds are noisier, which an angle from the edges (whose
  // interval is tight) shows as a worse gyro (40 s: 1.45e-5 deg/√h over the whole recording
  // against 1.02e-5 in the profile, the truth 1.09e-5). The model runs from the start, as a
  // session's would.
  const double scored_from_s = steady_from_s(all, c, capture.dither_freq_hz);
  std::optional<LockinPrior> warm;
  const LockinSection& l = profile.lockin;
  if (l.warm_starts()) {  // as a session would start
    const double a = kTwoPi * profile.effective_k_fringes_per_rad() *
                     deg_per_s_to_rad_per_s(profile.effective_dither_peak_rate_deg_per_s()) * kTwoPi *
                     profile.effective_dither_freq_hz();
    warm = LockinPrior{deg_per_s_to_rad_per_s(*l.rate_deg_per_s), *l.beta_rad, std::max(c.memory_turnarounds(), 1.0), a};
  }
  r.score = evaluate(capture, fits, c, all, warm, scored_from_s);
  Candidate joint = c;
  joint.kind = EstimatorKind::joint;
  r.lockin = identify_lockin(capture, c.kind == EstimatorKind::paper ? fit_window(capture, joint) : fits, all);
  auto deg_rth = [](double v) { return rad_per_rt_s_to_deg_per_rt_h(v); };
  const QualitySection& q = profile.quality;
  if (!r.score.ok && r.score.arw.below_resolution && q.arw_test_hi_deg_rth) {
    // Too small to resolve is not worse than the profile: its interval starts at zero, which
    // always reaches into the profile's (the rule for a measured figure below).
    r.items.push_back({"ARW", true,
                       fmt::format("below resolution: < {:.4g} deg/√h (95 % upper bound); profile {:.4g} ({:.4g}–{:.4g})",
                                   deg_rth(r.score.arw.upper), q.arw_test_deg_rth.value_or(0.0),
                                   q.arw_test_lo_deg_rth.value_or(0.0), *q.arw_test_hi_deg_rth)});
  } else if (!r.score.ok) {
    r.items.push_back({"ARW", false, "could not be measured: " + r.score.why_not});
  } else if (q.arw_test_hi_deg_rth) {
    // Still matches if its interval reaches into the profile's (not significantly worse).
    const bool ok = deg_rth(r.score.arw.lo) <= *q.arw_test_hi_deg_rth;
    r.items.push_back({"ARW", ok,
                       fmt::format("{:.4g} deg/√h (95 %: {:.4g}–{:.4g}); profile {:.4g} ({:.4g}–{:.4g})",
                                   deg_rth(r.score.arw.arw), deg_rth(r.score.arw.lo), deg_rth(r.score.arw.hi),
                                   q.arw_test_deg_rth.value_or(0.0), q.arw_test_lo_deg_rth.value_or(0.0),
                                   *q.arw_test_hi_deg_rth)});
  } else {
    r.items.push_back({"ARW", false, "the profile has no held-out ARW to compare with (not calibrated?)"});
  }
  if (l.rate_deg_per_s && r.lockin.ok) {
    const double now = rad_per_s_to_deg_per_s(r.lockin.lockin_rad_per_s);
    const double sp = l.rate_sigma_deg_per_s.value_or(kCheckDefaultRelSigma * *l.rate_deg_per_s);
    const double sn = rad_per_s_to_deg_per_s(r.lockin.lockin_sigma_rad_per_s);
    const double sigma = std::hypot(sp, sn);
    r.items.push_back({"Ω_L", std::abs(now - *l.rate_deg_per_s) <= kCheckSigma * sigma,
                       fmt::format("{:.5f} ± {:.5f} deg/s; profile {:.5f} ± {:.5f}", now, sn, *l.rate_deg_per_s, sp)});
  } else if (l.rate_deg_per_s) {
    r.items.push_back({"Ω_L", false, "could not be identified: " + r.lockin.why_not});
  }
  if (l.beta_rad && r.lockin.ok && l.beta_drifts()) {
    r.items.push_back({"β", true,
                       fmt::format("{:.4f} ± {:.4f} rad; profile {:.4f}, which drifted by {:+.3g} rad per hour while "
                                   "calibrated, so it is not compared",
                                   r.lockin.beta_rad, r.lockin.beta_sigma_rad, *l.beta_rad, *l.beta_drift_rad_per_h),
                       false});
  } else if (l.beta_rad && r.lockin.ok) {
    const double d = std::remainder(r.lockin.beta_rad - *l.beta_rad, kTwoPi);
    const double sp = l.beta_sigma_rad.value_or(kCheckDefaultRelSigma);
    const double sigma = std::hypot(sp, r.lockin.beta_sigma_rad);
    r.items.push_back({"β", std::abs(d) <= kCheckSigma * sigma,
                       fmt::format("{:.4f} ± {:.4f} rad; profile {:.4f} ± {:.4f}", r.lockin.beta_rad,
                                   r.lockin.beta_sigma_rad, *l.beta_rad, sp)});
  }
  r.pass = !r.items.empty() && std::all_of(r.items.begin(), r.items.end(), [](const CheckItem& i) { return i.pass; });
  return r;
}

}  // namespace rlgc::calib
