// rlgc simulate: run the virtual gyro + card and report the truth-based figures.
#include <chrono>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "gyro_options.hpp"
#include "json_file.hpp"
#include "progress.hpp"
#include "rlgc/core/quadrature_decoder.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::cli {
namespace {

struct SimulateOptions {
  GyroOptions gyro;
  std::string json_path;
};

struct GyroTally {
  std::uint64_t events = 0;
  std::vector<TurnaroundTruth> turnarounds;
  QuadratureDecoder decoder;
};

nlohmann::json gyro_json(const GyroTally& t, const sim::GyroParams& p, double duration_s) {
  const double k = p.k_fringes_per_rad();
  const TruthSummary truth = summarize_truth(t.turnarounds, k, p.dither_freq_hz);
  const double rw_theory = dither_random_walk_rad_per_rt_s(p.lockin_rad_per_s(), p.shape,
                                                           p.perimeter_m, p.dither_amp_rad_per_s(),
                                                           p.wavelength_m);
  nlohmann::json j{{"events", t.events},
                   {"turnarounds", truth.turnarounds},
                   {"duration_s", duration_s},
                   {"k_fringes_per_rad", k},
                   {"rw_theory_deg_rth", rad_per_rt_s_to_deg_per_rt_h(rw_theory)},
                   {"rw_true_deg_rth", rad_per_rt_s_to_deg_per_rt_h(truth.rw_rad_per_rt_s)},
                   {"turnaround_error_rms_rad", truth.step_rms_rad},
                   {"fresnel_rms_rel", truth.fresnel_rms_rel},
                   {"lost_edges", t.decoder.lost_edges()}};
  if (t.decoder.mode() == DecodeMode::quadrature) j["reversals"] = t.decoder.reversals();
  return j;
}

void run_simulate(const CLI::App& app, SimulateOptions& o) {
  if (std::string why = o.gyro.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  const bool single = o.gyro.channels == "single";
  for (auto& g : o.gyro.card.gyros) g.detector.quadrature = !single;
  auto json = open_json("--json", o.json_path);

  const auto wall_start = std::chrono::steady_clock::now();
  sim::VirtualCard card(o.gyro.card);
  const ChannelMap& map = card.info().channels;
  std::vector<GyroTally> tally;
  for (std::size_t g = 0; g < card.gyro_count(); ++g) {
    tally.push_back(GyroTally{0, {}, QuadratureDecoder(single ? DecodeMode::single_channel
                                                             : DecodeMode::quadrature)});
  }
  Progress progress("simulating");
  EventBlock block;
  std::uint64_t total_events = 0;
  while (card.read(block)) {
    total_events += block.events.size();
    for (const CrossingEvent& e : block.events) {
      const auto route = map.route(e.channel);
      if (!route) continue;
      GyroTally& t = tally[route->gyro];
      ++t.events;
      (void)t.decoder.feed(route->role, e.edge);
    }
    for (const TurnaroundTruth& turn : block.turnarounds) tally[turn.gyro].turnarounds.push_back(turn);
    progress.update(card.time_s(), o.gyro.card.duration_s);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  const double duration = o.gyro.card.duration_s;
  nlohmann::json result = gyro_json(tally[0], o.gyro.card.gyros[0], duration);
  result["events"] = total_events;
  result["clock_hz"] = o.gyro.card.clock_hz;
  result["channels"] = o.gyro.channels;
  result["seed"] = o.gyro.card.seed;
  result["wall_time_s"] = wall_s;
  result["realtime_factor"] = duration / wall_s;
  if (tally.size() > 1) {
    result["gyros"] = nlohmann::json::array();
    for (std::size_t g = 0; g < tally.size(); ++g) {
      result["gyros"].push_back(gyro_json(tally[g], o.gyro.card.gyros[g], duration));
    }
  }

  const sim::GyroParams& p = o.gyro.card.gyros[0];
  fmt::print("virtual gyro: {} {} m, Ω_L {} deg/s, dither {} Hz × {} deg/s, clock {:g} Hz, {} s\n",
             to_string(p.shape), p.perimeter_m, p.lockin_deg_per_s, p.dither_freq_hz,
             p.dither_amp_deg_per_s, o.gyro.card.clock_hz, duration);
  fmt::print("events        {} ({:.3g} M/s), {} turnarounds, {} lost edges\n", total_events,
             static_cast<double>(total_events) / duration / 1e6,
             result["turnarounds"].get<std::size_t>(), result["lost_edges"].get<std::uint64_t>());
  fmt::print("random walk   true {:.5f} deg/rt-h, eq. 6 {:.5f} deg/rt-h\n",
             result["rw_true_deg_rth"].get<double>(), result["rw_theory_deg_rth"].get<double>());
  fmt::print("turnaround    error RMS {:.4g} rad, first-order Fresnel residual {:.2f} %\n",
             result["turnaround_error_rms_rad"].get<double>(),
             100.0 * result["fresnel_rms_rel"].get<double>());
  fmt::print("speed         {:.1f}× real time ({:.2f} s wall)\n", duration / wall_s, wall_s);
  if (json) json->write(result);
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Run the virtual gyro and counter card; report truth-based random walk");
  add_gyro_options(*sub, options->gyro);
  sub->add_option("--json", options->json_path, "write the summary as JSON to this file");
  sub->callback([sub, options] { run_simulate(*sub, *options); });
}

}  // namespace rlgc::cli
