// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Turns one gyro's comparator edges into a signed phase index.
//
// Quadrature mode: A ∝ sin ψ, B ∝ cos ψ. The two comparator levels (a, b) give the quadrant
// of ψ: (1,1) → (0, π/2), (1,0) → (π/2, π), (0,0) → (π, 3π/2), (0,1) → (3π/2, 2π); every edge
// moves one quadrant up or down, so each edge sits at ψ = level·π/2 and carries its direction.
//
// Single-channel mode (the paper's: only the zero crossings of sin ψ): each edge sits at
// ψ = level·π, but one channel cannot tell the direction of motion, so the caller supplies
// it (from the dither pick-off or the dither drive) with set_direction().
//
// On either channel rising and falling edges must alternate. Two edges of the same kind in a
// row mean one was lost; the phase index is then off by an unknown amount, so the decoder
// counts it, reports a discontinuity and resynchronises instead of silently miscounting.
#include <cstdint>
#include <optional>
#include <string_view>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc {

enum class DecodeMode : std::uint8_t { quadrature, single_channel };

/// "quadrature" / "single_channel"; nullopt for anything else.
std::optional<DecodeMode> parse_decode_mode(std::string_view name);
std::string_view to_string(DecodeMode mode);

enum class DecodeStatus : std::uint8_t {
  ok,           ///< level and direction are valid
  syncing,      ///< not enough edges yet to know the quadrant
  lost_edge,    ///< an impossible transition: index continuity is broken here
  ignored,      ///< an edge the mode does not use (B in single-channel mode, pick-off)
};

struct DecodedEdge {
  DecodeStatus status = DecodeStatus::syncing;
  /// ψ at this edge = level · phase_step_rad(), relative to where decoding started.
  std::int64_t level = 0;
  /// +1 phase increasing, −1 decreasing.
  int direction = 0;
  /// Same level as the previous valid edge: the phase turned around between the two.
  bool reversal = false;
};

class QuadratureDecoder {
 public:
  explicit QuadratureDecoder(DecodeMode mode = DecodeMode::quadrature) : mode_(mode) {}

  DecodedEdge feed(SignalRole role, Edge edge);

  /// Single-channel mode only: the direction of phase motion from now on (+1 / −1).
  void set_direction(int direction) { direction_ = direction >= 0 ? 1 : -1; }
  /// Forget the state (after a stream gap); counters are kept.
  void resync();

  [[nodiscard]] DecodeMode mode() const { return mode_; }
  [[nodiscard]] double phase_step_rad() const;
  [[nodiscard]] std::uint64_t lost_edges() const { return lost_edges_; }
  [[nodiscard]] std::uint64_t reversals() const { return reversals_; }

 private:
  DecodedEdge feed_quadrature(SignalRole role, Edge edge);
  DecodedEdge feed_single(Edge edge);
  DecodedEdge finish(std::int64_t level, int direction);

  DecodeMode mode_;
  // Comparator levels as last seen; -1 = unknown.
  int a_ = -1;
  int b_ = -1;
  /// Unwrapped interval index: ψ ∈ (interval·step, (interval+1)·step).
  std::int64_t interval_ = 0;
  bool synced_ = false;
  int direction_ = 1;
  bool have_previous_ = false;
  std::int64_t previous_level_ = 0;
  std::uint64_t lost_edges_ = 0;
  std::uint64_t reversals_ = 0;
};

}  // namespace rlgc
