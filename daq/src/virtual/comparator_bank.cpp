// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/comparator_bank.hpp"

#include <algorithm>
#include <cmath>

#include <gsl/gsl_cdf.h>

#include "counter_normal.hpp"
#include "floor_int.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/angle_series.hpp"

namespace rlgc::sim {
namespace {

/// Noise is drawn only where the input is within this many noise RMS of a switching level
/// (comparator_bank.hpp: a draw beyond it has probability 1.2e-15).
constexpr double kNoiseReach_sigma = 8.0;

/// How much wider than a band (in ψ) the stretch scanned for it may come out when its ends
/// are guessed rather than solved for; small beside the gap between bands (checked).
constexpr double kBandSlack_rad = 0.02;

/// SplitMix64's increment: splitmix64(s + k·γ) is the k-th output of the generator started at s.
constexpr std::uint64_t kSplitMixGamma = 0x9e3779b97f4a7c15ULL;
/// Mixed into the bank's seed to give each channel a stream of its own.
constexpr std::uint64_t kSeedA = 0x41;
constexpr std::uint64_t kSeedB = 0x42;

/// Next ψ strictly beyond `from` in direction `dir` where sin(ψ + phase) = x; both solution
/// families (asin x and π − asin x) are tried. Returns false if |x| ≥ 1 (never reached).
bool next_level(double from, int dir, double x, double asin_x, double phase, double& level) {
  if (!(std::abs(x) < 1.0)) return false;
  const double bases[2] = {asin_x - phase, kPi - asin_x - phase};
  bool found = false;
  for (const double b : bases) {
    const double turns = (from - b) / kTwoPi;
    double candidate =
        dir > 0 ? b + kTwoPi * (std::floor(turns) + 1.0) : b + kTwoPi * (std::ceil(turns) - 1.0);
    // `from` is often a level found just before: rounding must not find it again.
    if (dir > 0 ? candidate <= from : candidate >= from) candidate += dir * kTwoPi;
    if (!found || (dir > 0 ? candidate < level : candidate > level)) level = candidate;
    found = true;
  }
  return true;
}

}  // namespace

ComparatorBank::ComparatorBank(const DetectorParams& params, double initial_psi_rad,
                               std::uint64_t seed)
    : params_(params),
      channels_{Channel{SignalRole::a, 0.0, params.offset_a},
                Channel{SignalRole::b, kPi / 2.0 + params.quadrature_error_rad, params.offset_b}},
      active_channels_(params.quadrature ? 2 : 1),
      ideal_(params.offset_a == 0.0 && params.offset_b == 0.0 && params.hysteresis == 0.0 &&
             params.noise_rms == 0.0 && params.quadrature_error_rad == 0.0) {
  const double reach = kNoiseReach_sigma * params.noise_rms;
  for (auto& c : channels_) {
    c.noise_seed = detail::splitmix64(seed ^ (c.role == SignalRole::a ? kSeedA : kSeedB));
    c.high = std::sin(initial_psi_rad + c.phase_rad) + c.offset > 0.0;
    // The switching levels are ±hysteresis − offset − noise in units of sin(ψ + phase).
    c.band_lo = -params.hysteresis - c.offset - reach;
    c.band_hi = params.hysteresis - c.offset + reach;
    c.asin_band_lo = std::abs(c.band_lo) < 1.0 ? std::asin(c.band_lo) : 0.0;
    c.asin_band_hi = std::abs(c.band_hi) < 1.0 ? std::asin(c.band_hi) : 0.0;
  }
  if (params.noisy()) {
    inv_noise_rms_ = 1.0 / params.noise_rms;
    for (std::size_t j = 0; j < tail_bound_.size(); ++j) {
      tail_bound_[j] = gsl_cdf_ugaussian_P(-static_cast<double>(j) * kTailStep_sigma);
    }
  }
  monotonic_in_band_ = std::all_of(channels_.begin(), channels_.end(), [](const Channel& c) {
    return c.band_lo > -1.0 && c.band_hi < 1.0;
  });
  for (auto& c : channels_) {
    // With θ = ψ + phase: the rising band is θ ∈ [asin lo, asin hi], the falling one
    // θ ∈ [π − asin hi, π − asin lo] (mod 2π); offsets from the first edge.
    c.band_edges_rad = {0.0, c.asin_band_hi - c.asin_band_lo, kPi - c.asin_band_hi - c.asin_band_lo,
                        kPi - 2.0 * c.asin_band_lo, kTwoPi};
    const double gap = std::min(c.band_edges_rad[2] - c.band_edges_rad[1], c.band_edges_rad[4] - c.band_edges_rad[3]);
    guess_band_ends_ = guess_band_ends_ && gap > 4.0 * kBandSlack_rad;
    // A stretch scanned for a band may reach kBandSlack_rad beyond it (guessed ends) and a
    // hair more (rounding): 0.9 of the series' reach leaves that room.
    c.band_series = std::abs(c.band_lo) < 1.0 && std::abs(c.band_hi) < 1.0 &&
                    std::max(std::abs(c.asin_band_lo), std::abs(c.asin_band_hi)) < 0.9 * kSinNearZeroReach_rad;
  }
}

double ComparatorBank::switch_level(const Channel& c) const {
  const double threshold = c.high ? -params_.hysteresis : params_.hysteresis;
  return threshold - c.offset - c.noise;
}

void ComparatorBank::scan_piece(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a,
                                double psi_b, std::vector<AnalogEdge>& out) const {
  if (psi_a == psi_b) return;
  const int dir = psi_b > psi_a ? 1 : -1;
  double from = psi_a;
  double level = 0.0;
  double x = switch_level(c);
  while (next_level(from, dir, x, c.asin_of_level(x), c.phase_rad, level) &&
         (dir > 0 ? level <= psi_b : level >= psi_b)) {
    const double u = segment.solve(level, ua, ub, psi_a, psi_b);
    out.push_back(AnalogEdge{segment.t0_s() + u * segment.h_s(), c.role,
                             c.high ? Edge::falling : Edge::rising});
    c.high = !c.high;
    from = level;
    x = switch_level(c);
  }
}

void ComparatorBank::scan_piece_ideal(const PhaseSegment& segment, double ua, double ub,
                                      std::vector<AnalogEdge>& out) const {
  constexpr double kQuarter = kPi / 2.0;
  constexpr double kQuartersPerRad = 2.0 / kPi;
  const double psi_a = segment.value(ua);
  const double psi_b = segment.value(ub);
  const std::int64_t qa = floor_to_int64(psi_a * kQuartersPerRad);
  const std::int64_t qb = floor_to_int64(psi_b * kQuartersPerRad);
  if (qa == qb) return;
  const bool up = qb > qa;
  // Levels crossed: (qa, qb] going up, (qb, qa] going down, in the order they are met.
  const std::int64_t first = up ? qa + 1 : qa;
  const std::int64_t last = up ? qb : qb + 1;
  const std::int64_t step = up ? 1 : -1;
  for (std::int64_t k = first;; k += step) {
    // A = sin ψ switches at even k, B = cos ψ at odd k; going up, A rises at k ≡ 0 (mod 4),
    // B falls at 1, A falls at 2, B rises at 3; going down the other way round.
    const auto mod4 = static_cast<int>(((k % 4) + 4) % 4);
    const bool is_a = (mod4 & 1) == 0;
    if (is_a || active_channels_ == 2) {
      const bool rising_up = mod4 == 0 || mod4 == 3;
      const double u = segment.solve(static_cast<double>(k) * kQuarter, ua, ub, psi_a, psi_b);
      out.push_back(AnalogEdge{segment.t0_s() + u * segment.h_s(), is_a ? SignalRole::a : SignalRole::b,
                               rising_up == up ? Edge::rising : Edge::falling});
    }
    if (k == last) break;
  }
}

void ComparatorBank::enter_cell(Channel& c, std::int64_t cell) {
  c.noise_cell = cell;
  // The SplitMix64 sequence from the channel's seed, indexed by the cell: a cell's noise is a
  // pure function of (seed, channel, cell), whichever cells were visited before it.
  c.noise_u = detail::unit_open(detail::splitmix64(c.noise_seed + static_cast<std::uint64_t>(cell) * kSplitMixGamma));
  c.noise_known = false;
}

bool ComparatorBank::noise_can_reach(const Channel& c, double input_a, double input_b) const {
  // The noise z (in σ) must pass −d to switch a high comparator (d: how far the cell's lowest
  // input lies above the falling threshold), or pass +d for a low one; with z = Φ⁻¹(u) that is
  // u ≤ Φ(−d), resp. 1 − u ≤ Φ(−d). Φ(−d) is bounded from above by the table at the grid
  // point below d, so "no" is always exact and "maybe" is settled by the noise itself.
  const double d = c.high ? (std::min(input_a, input_b) - (-params_.hysteresis - c.offset)) * inv_noise_rms_
                          : ((params_.hysteresis - c.offset) - std::max(input_a, input_b)) * inv_noise_rms_;
  const double tail = c.high ? c.noise_u : 1.0 - c.noise_u;
  constexpr double kStepsPerSigma = 1.0 / kTailStep_sigma;
  const double grid = (d - kTailMargin_sigma) * kStepsPerSigma;
  if (!(grid >= 0.0)) return true;
  if (grid >= static_cast<double>(kTailSteps)) return false;
  // A signed conversion: to an unsigned type it takes several instructions more.
  return tail <= tail_bound_[static_cast<std::size_t>(static_cast<int>(grid))];
}

bool ComparatorBank::level_in_range(const Channel& c, double input_a, double input_b) const {
  // The input is monotonic over the part, so its extremes are at the ends; the margin (far
  // above the rounding of ψ or of sin) leaves the exact decision to scan_piece.
  constexpr double kMargin = 1e-7;
  const double x = switch_level(c);
  return c.high ? std::min(input_a, input_b) <= x + kMargin : std::max(input_a, input_b) >= x - kMargin;
}

/// Over the whole piece: the input sin(ψ + phase), the switching levels found by next_level.
struct ComparatorBank::AnyPhase {
  const ComparatorBank& bank;
  Channel& c;
  [[nodiscard]] double input(double psi) const { return std::sin(psi + c.phase_rad); }
  void scan(const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
            std::vector<AnalogEdge>& out) const {
    bank.scan_piece(c, segment, ua, ub, psi_a, psi_b, out);
  }
};

/// Inside one band, where θ = ψ + phase lies within π/2 of 0 (sign +1) or of π (sign −1):
/// the input is sign·sin(ψ − centre), monotonic, and a level x is met at one ψ only,
/// centre + sign·asin x.
struct ComparatorBank::OneBand {
  const ComparatorBank& bank;
  Channel& c;
  double centre_rad;
  double sign;
  [[nodiscard]] double input(double psi) const {
    const double delta = psi - centre_rad;
    return sign * (c.band_series ? sin_near_zero(delta) : std::sin(delta));
  }
  void scan(const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
            std::vector<AnalogEdge>& out) const {
    if (psi_a == psi_b) return;
    const bool up = psi_b > psi_a;
    double from = psi_a;
    for (;;) {
      const double x = bank.switch_level(c);
      if (!(std::abs(x) < 1.0)) return;
      const double level = centre_rad + sign * c.asin_of_level(x);
      // Strictly beyond `from`: a level just switched at is not met again.
      if (!(up ? level > from && level <= psi_b : level < from && level >= psi_b)) return;
      const double u = segment.solve(level, ua, ub, psi_a, psi_b);
      out.push_back(AnalogEdge{segment.t0_s() + u * segment.h_s(), c.role, c.high ? Edge::falling : Edge::rising});
      c.high = !c.high;
      from = level;
    }
  }
};

template <typename Phase>
void ComparatorBank::scan_cell_part(const Phase& phase, const PhaseSegment& segment, double ua, double ub,
                                    double psi_a, double psi_b, double input_a, double input_b,
                                    std::vector<AnalogEdge>& out) {
  Channel& c = phase.c;
  if (!c.noise_known) {
    if (monotonic_in_band_ && !noise_can_reach(c, input_a, input_b)) return;
    c.noise = params_.noise_rms * gsl_cdf_ugaussian_Pinv(c.noise_u);
    c.noise_known = true;
    // A noise jump across the threshold switches the comparator right away. This part starts
    // at the cell's sample, or where the cell's earlier parts were shown not to switch.
    const double level = switch_level(c);
    if (c.high ? input_a <= level : input_a >= level) {
      out.push_back(AnalogEdge{segment.t0_s() + ua * segment.h_s(), c.role, c.high ? Edge::falling : Edge::rising});
      c.high = !c.high;
    }
  } else if (monotonic_in_band_ && !level_in_range(c, input_a, input_b)) {
    return;
  }
  phase.scan(segment, ua, ub, psi_a, psi_b, out);
}

template <typename Phase>
void ComparatorBank::scan_cells(const Phase& phase, const PhaseSegment& segment, double ua, double ub,
                                double psi_a, double psi_b, std::vector<AnalogEdge>& out) {
  Channel& c = phase.c;
  const std::int64_t start_cell =
      floor_to_int64((segment.t0_s() + ua * segment.h_s()) * params_.noise_bandwidth_hz - kNoiseGridOffset_cells);
  if (start_cell > c.noise_cell) enter_cell(c, start_cell);
  double u = ua;
  double psi_u = psi_a;
  double input_u = phase.input(psi_u);
  // Walk the noise cells the stretch spans; the cell index advances every pass. Each cell's
  // end input is the next one's start: one input evaluation per cell.
  for (;;) {
    const double cell_end_u = grid_.u_of_cell0 + static_cast<double>(c.noise_cell + 1) * grid_.u_per_cell;
    const bool last = cell_end_u >= ub;
    const double end_u = last ? ub : cell_end_u;
    const double psi_end = last ? psi_b : segment.value(end_u);
    const double input_end = phase.input(psi_end);
    scan_cell_part(phase, segment, u, end_u, psi_u, psi_end, input_u, input_end, out);
    if (last) return;
    if (cell_end_u > u) {
      u = cell_end_u;
      psi_u = psi_end;
      input_u = input_end;
    }
    enter_cell(c, c.noise_cell + 1);
  }
}

void ComparatorBank::scan_banded(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a,
                                 double psi_b, double u_per_rad, std::vector<AnalogEdge>& out) {
  if (psi_a == psi_b) return;
  const bool up = psi_b > psi_a;
  const auto& edges = c.band_edges_rad;
  // The period of ψ holding psi_a, counted from the rising band's lower edge, and the stretch
  // [edges[k], edges[k + 1]) of it where psi_a lies (rounding may put psi_a a hair outside
  // [0, 2π): it then starts in the first or last stretch, an edge it will meet at once).
  // ψ is continuous from one piece to the next: the last piece's period and stretch usually
  // still hold psi_a.
  double period = c.band_period_rad;
  int k = c.band_stretch;
  if (const double r = psi_a - period; !(r >= edges[k] && r < edges[k + 1])) {
    const double origin = c.asin_band_lo - c.phase_rad;
    constexpr double kTurnsPerRad = 1.0 / kTwoPi;
    period = origin + kTwoPi * std::floor((psi_a - origin) * kTurnsPerRad);
    const double r0 = psi_a - period;
    k = 0;
    while (k < 3 && r0 >= edges[k + 1]) ++k;
  }
  // The secant over the whole piece guesses the band's ends.
  double u_from = ua;
  double psi_from = psi_a;
  for (;;) {
    const double edge = period + edges[up ? k + 1 : k];
    const bool last = up ? edge >= psi_b : edge <= psi_b;
    const bool in_band = k % 2 == 0;  // stretches 0 and 2
    double u_to = ub;
    double psi_to = psi_b;
    if (!last) {
      // Where the stretch ends needs no precision: a band may be scanned a little wider than
      // it is (no draw there can switch the channel). So the secant's guess serves when it
      // lands within kBandSlack_rad beyond a band's end or before its start (it aims at the
      // middle of that slack); otherwise the edge is solved for.
      const double outward = (up ? 1.0 : -1.0) * (in_band ? 1.0 : -1.0);
      const double aim = edge + outward * (0.5 * kBandSlack_rad);
      const double guess_u = ua + (aim - psi_a) * u_per_rad;
      const double guess_psi = segment.value(guess_u);
      const double past = (guess_psi - edge) * outward;
      if (guess_band_ends_ && past >= 0.0 && past <= kBandSlack_rad && guess_u > u_from && guess_u < ub) {
        u_to = guess_u;
        psi_to = guess_psi;
      } else {
        u_to = segment.solve(edge, u_from, ub, psi_from, psi_b);
        psi_to = edge;
      }
    }
    if (in_band) {
      // θ = ψ + phase lies within the band's reach of 0 (stretch 0) or π (stretch 2); at
      // ψ = period it is asin band_lo (mod 2π).
      const OneBand band{*this, c, period - c.asin_band_lo + (k == 0 ? 0.0 : kPi), k == 0 ? 1.0 : -1.0};
      scan_cells(band, segment, u_from, u_to, psi_from, psi_to, out);
    }
    if (last) {
      c.band_period_rad = period;
      c.band_stretch = k;
      return;
    }
    u_from = u_to;
    psi_from = psi_to;
    if (up) {
      if (++k == 4) {
        k = 0;
        period += kTwoPi;
      }
    } else if (--k < 0) {
      k = 3;
      period -= kTwoPi;
    }
  }
}

void ComparatorBank::scan_noisy(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a,
                                double psi_b, std::vector<AnalogEdge>& out) {
  if (psi_a == psi_b) return;
  const int dir = psi_b > psi_a ? 1 : -1;
  auto in_band = [&c](double psi) {
    const double x = std::sin(psi + c.phase_rad);
    return x >= c.band_lo && x <= c.band_hi;
  };
  auto beyond_end = [&](double psi) { return dir > 0 ? psi >= psi_b : psi <= psi_b; };
  // Stretches between the points where the input meets a band edge are wholly in or out.
  double from = psi_a;
  double u_from = ua;
  for (;;) {
    double edge = 0.0;
    bool found = false;
    for (const auto& [x, asin_x] : {std::pair{c.band_lo, c.asin_band_lo}, std::pair{c.band_hi, c.asin_band_hi}}) {
      double level = 0.0;
      if (next_level(from, dir, x, asin_x, c.phase_rad, level) && (!found || (dir > 0 ? level < edge : level > edge))) {
        edge = level;
        found = true;
      }
    }
    const bool last = !found || beyond_end(edge);
    const double to = last ? psi_b : edge;
    const double u_to = last ? ub : segment.solve(edge, u_from, ub, segment.value(u_from), psi_b);
    // Judged at the stretch's middle: an edge the input only touches changes nothing.
    if (in_band(0.5 * (from + to))) scan_cells(AnyPhase{*this, c}, segment, u_from, u_to, from, to, out);
    if (last) return;
    from = edge;
    u_from = u_to;
  }
}

void ComparatorBank::process(const PhaseSegment& segment, std::vector<AnalogEdge>& out) {
  std::array<double, 4> breaks{};
  const int pieces = segment.monotonic_pieces(breaks);
  if (!ideal_) {
    process_real(segment, breaks, pieces, out);
    return;
  }
  // Both channels' levels, met in order.
  for (int i = 0; i < pieces; ++i) scan_piece_ideal(segment, breaks[i], breaks[i + 1], out);
}

void ComparatorBank::process_real(const PhaseSegment& segment, const std::array<double, 4>& breaks, int pieces,
                                  std::vector<AnalogEdge>& out) {
  if (params_.noisy()) {
    const double inv_h = 1.0 / segment.h_s();
    grid_.u_per_cell = inv_h / params_.noise_bandwidth_hz;
    grid_.u_of_cell0 = (kNoiseGridOffset_cells / params_.noise_bandwidth_hz - segment.t0_s()) * inv_h;
  }
  for (int i = 0; i < pieces; ++i) {
    const double pa = breaks[i];
    const double pb = breaks[i + 1];
    const std::size_t piece_first = out.size();
    std::size_t a_end = piece_first;
    const double psi_a = segment.value(pa);
    const double psi_b = segment.value(pb);
    // The banded scan's secant slope: one division per piece for both channels (scan_banded
    // returns before using it when ψ stands still).
    const bool banded = params_.noisy() && monotonic_in_band_;
    const double u_per_rad = banded ? (pb - pa) / (psi_b - psi_a) : 0.0;
    for (std::size_t c = 0; c < active_channels_; ++c) {
      if (banded) {
        scan_banded(channels_[c], segment, pa, pb, psi_a, psi_b, u_per_rad, out);
      } else if (params_.noisy()) {
        scan_noisy(channels_[c], segment, pa, pb, psi_a, psi_b, out);
      } else {
        scan_piece(channels_[c], segment, pa, pb, psi_a, psi_b, out);
      }
      if (c == 0) a_end = out.size();
    }
    // A and B were scanned one after the other, each in time order; the card needs them
    // merged (ties keep A first, as a stable sort would).
    const auto begin = out.begin() + static_cast<std::ptrdiff_t>(piece_first);
    const auto mid = out.begin() + static_cast<std::ptrdiff_t>(a_end);
    if (begin != mid && mid != out.end() && mid->time_s < (mid - 1)->time_s) {
      std::inplace_merge(begin, mid, out.end(),
                         [](const AnalogEdge& x, const AnalogEdge& y) { return x.time_s < y.time_s; });
    }
  }
}

}  // namespace rlgc::sim
