// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The two quadrature photodiodes of one gyro and their comparators.
//
// A = sin ψ + offset_a + noise, B = cos(ψ + quadrature error) + offset_b + noise. A comparator
// goes high when its input reaches +hysteresis and low when it falls to −hysteresis.
// Without noise the switching points are fixed phase levels, found exactly on each monotonic
// piece of ψ(t). Noise is sampled at the noise bandwidth and held between samples; the
// levels move with it, and a jump of the noise across a threshold switches the comparator at
// the sample instant. Near a turnaround ψ lingers by a level, so noise there makes chatter,
// as on a real bench.
//
// Noise is drawn only where it can matter: while a channel's input lies within
// kNoiseReach_sigma noise RMS of its switching levels. Farther out no draw of the held
// noise can switch it but one beyond that many σ (probability 1.2e-15 per sample at 8σ, a
// few per 10¹⁴ noise samples), and the value is never used; a channel entering the band
// draws its cell's sample then, which is the same distribution as drawing every cell. Inside
// the band a cell draws a uniform deviate u, and its noise Φ⁻¹(u)·σ only where u says the
// noise could reach a threshold over the cell (docs/virtual-gyro.md, Detector).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "rlgc/daq/virtual/analog_edge.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"
#include "rlgc/daq/virtual/phase_segment.hpp"

namespace rlgc::sim {

class ComparatorBank {
 public:
  ComparatorBank(const DetectorParams& params, double initial_psi_rad, std::uint64_t seed);

  /// Appends, in time order, every edge while ψ follows the segment.
  void process(const PhaseSegment& segment, std::vector<AnalogEdge>& out);

  /// Noise cell k spans [(k + offset)/bandwidth, (k + 1 + offset)/bandwidth): the detector's
  /// noise is not sampled in step with the card's clock. (With cells at whole multiples of
  /// 1/bandwidth, every noise jump of a 5 MHz detector fell exactly on a 100 MHz tick, and
  /// rounding alone chose which of two ticks it got.) 2 − the golden ratio: no card rate
  /// puts a tick there.
  static constexpr double kNoiseGridOffset_cells = 0.3819660112501051;

 private:
  struct Channel {
    SignalRole role;
    double phase_rad;  // input = sin(ψ + phase) + offset + noise
    double offset;
    double noise = 0.0;            ///< the current cell's noise, once noise_known
    double noise_u = 0.5;          ///< its uniform deviate: noise = Φ⁻¹(noise_u)·σ
    bool noise_known = false;
    std::int64_t noise_cell = std::numeric_limits<std::int64_t>::min();  ///< the cell noise_u was drawn for (none yet)
    std::uint64_t noise_seed = 0;  ///< the start of the channel's noise stream
    bool high = false;
    /// Where noise can switch it: sin(ψ + phase) within [band_lo, band_hi]; asin of each
    /// (NaN when beyond ±1: never reached).
    double band_lo = -1.0;
    double band_hi = 1.0;
    double asin_band_lo = 0.0;
    double asin_band_hi = 0.0;
    /// When every band lies inside (−1, 1): the ψ where the input enters and leaves its bands
    /// over one period, from the rising band's lower edge (ψ = asin band_lo − phase): enter,
    /// leave, enter, leave, the next period's first edge.
    std::array<double, 5> band_edges_rad{};
    /// Where the last piece scanned ended: the period (ψ of its rising band's lower edge) and
    /// the stretch [band_edges_rad[k], band_edges_rad[k + 1]) of it.
    double band_period_rad = std::numeric_limits<double>::quiet_NaN();  // none yet
    int band_stretch = 0;
    /// Every band lies near enough to θ = 0 or π for the input to be evaluated by a short
    /// series there (sin_near_zero) instead of libm's sin.
    bool band_series = false;
    // asin of the last switch level seen in each state; the levels change only with noise.
    struct AsinCache {
      double x = 2.0;  // outside [-1, 1]: nothing cached yet
      double asin_x = 0.0;
    };
    std::array<AsinCache, 2> asin_cache{};
    /// asin of a switching level, cached per state (the levels change only with the noise).
    double asin_of_level(double x) {
      auto& cache = asin_cache[high ? 1 : 0];
      if (cache.x != x) cache = {x, std::asin(std::clamp(x, -1.0, 1.0))};
      return cache.asin_x;
    }
  };
  struct AnyPhase;
  struct OneBand;

  /// process() for a detector with offsets, hysteresis, noise or a quadrature error. Kept
  /// out of line: inlined, its size kept the ideal detector's integrator step from being
  /// inlined into the card's loop (rlgc simulate 3 % slower, measured).
  [[gnu::noinline]] void process_real(const PhaseSegment& segment, const std::array<double, 4>& breaks, int pieces,
                                      std::vector<AnalogEdge>& out);
  /// Input threshold in units of sin(ψ + phase) for the channel's next switch.
  [[nodiscard]] double switch_level(const Channel& c) const;
  /// One channel over a monotonic piece whose ends have phases psi_a, psi_b: every level met.
  void scan_piece(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
                  std::vector<AnalogEdge>& out) const;
  /// The paper's ideal detector: both channels switch exactly at ψ = k·π/2.
  void scan_piece_ideal(const PhaseSegment& segment, double ua, double ub,
                        std::vector<AnalogEdge>& out) const;
  /// One channel over a monotonic piece with noise: only the stretches in its band.
  void scan_noisy(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
                  std::vector<AnalogEdge>& out);
  /// The same when the bands lie inside (−1, 1), from their fixed edges in ψ (one reduction
  /// per piece instead of two level searches per stretch). u_per_rad is the piece's secant
  /// slope (ub − ua)/(psi_b − psi_a), shared by both channels.
  void scan_banded(Channel& c, const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
                   double u_per_rad, std::vector<AnalogEdge>& out);
  /// The same over a stretch in the band, walking its noise cells. Phase (AnyPhase or
  /// OneBand) gives the channel, its input (sin(ψ + phase) without offset and noise) and the
  /// exact switching search over a part of a cell.
  template <typename Phase>
  void scan_cells(const Phase& phase, const PhaseSegment& segment, double ua, double ub, double psi_a, double psi_b,
                  std::vector<AnalogEdge>& out);
  /// A new noise cell: its uniform deviate u is drawn, the noise Φ⁻¹(u)·σ only when needed.
  void enter_cell(Channel& c, std::int64_t cell);
  /// Over a part of the current cell whose ends have these inputs (without offset and noise):
  /// false only if the cell's noise cannot switch the channel there (decided from u alone).
  [[nodiscard]] bool noise_can_reach(const Channel& c, double input_a, double input_b) const;
  /// The same once the noise is known: false only if the switching level lies beyond the
  /// input's range over the part.
  [[nodiscard]] bool level_in_range(const Channel& c, double input_a, double input_b) const;
  template <typename Phase>
  void scan_cell_part(const Phase& phase, const PhaseSegment& segment, double ua, double ub, double psi_a,
                      double psi_b, double input_a, double input_b, std::vector<AnalogEdge>& out);

  /// Φ(−j·kTailStep_sigma): the chance that the noise passes j steps of σ in one direction.
  /// The last entry lies below every uniform deviate drawn (≥ 2⁻⁵⁴), so beyond the table no
  /// noise reaches.
  static constexpr double kTailStep_sigma = 0.25;
  static constexpr std::size_t kTailSteps = 37;  // up to 9σ: Φ(−9) = 1.1e-19
  /// Subtracted from d before the table is read: a rounding of the inputs never says "no"
  /// where the exact comparison says "maybe".
  static constexpr double kTailMargin_sigma = 1e-6;

  DetectorParams params_;
  std::array<Channel, 2> channels_;
  double inv_noise_rms_ = 0.0;
  std::array<double, kTailSteps> tail_bound_{};
  std::size_t active_channels_;  // A only, or A and B
  bool ideal_;                    // no offset, hysteresis, noise or quadrature error
  /// Every band lies inside (−1, 1), so over a stretch in a band the input is monotonic (it
  /// turns only at ±1); otherwise each cell is searched.
  bool monotonic_in_band_ = false;
  /// The noise cells in the current segment's u: cell k starts at u_of_cell0 + k·u_per_cell.
  struct CellGrid {
    double u_per_cell = 0.0;
    double u_of_cell0 = 0.0;
  };
  CellGrid grid_;
  /// The gaps between bands are wide enough for their ends to be guessed (scan_banded).
  bool guess_band_ends_ = true;
};

}  // namespace rlgc::sim
