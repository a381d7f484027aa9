// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/quadrature_decoder.hpp"

#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

/// Quadrant of ψ (mod 4) from the comparator levels of A ∝ sin ψ and B ∝ cos ψ.
int quadrant(int a, int b) {
  if (a == 1) return b == 1 ? 0 : 1;
  return b == 1 ? 3 : 2;
}

int level_of(Edge e) { return e == Edge::rising ? 1 : 0; }

}  // namespace

std::optional<DecodeMode> parse_decode_mode(std::string_view name) {
  if (name == "quadrature") return DecodeMode::quadrature;
  if (name == "single_channel") return DecodeMode::single_channel;
  return std::nullopt;
}

std::string_view to_string(DecodeMode mode) {
  return mode == DecodeMode::quadrature ? "quadrature" : "single_channel";
}

double QuadratureDecoder::phase_step_rad() const {
  return mode_ == DecodeMode::quadrature ? kPi / 2.0 : kPi;
}

void QuadratureDecoder::resync() {
  a_ = -1;
  b_ = -1;
  synced_ = false;
  have_previous_ = false;
}

DecodedEdge QuadratureDecoder::feed(SignalRole role, Edge edge) {
  if (role == SignalRole::pickoff) return DecodedEdge{DecodeStatus::ignored, 0, 0, false};
  if (mode_ == DecodeMode::single_channel) {
    if (role != SignalRole::a) return DecodedEdge{DecodeStatus::ignored, 0, 0, false};
    return feed_single(edge);
  }
  return feed_quadrature(role, edge);
}

DecodedEdge QuadratureDecoder::finish(std::int64_t level, int direction) {
  DecodedEdge out{DecodeStatus::ok, level, direction, false};
  if (have_previous_ && level == previous_level_) {
    out.reversal = true;
    ++reversals_;
  }
  have_previous_ = true;
  previous_level_ = level;
  return out;
}

DecodedEdge QuadratureDecoder::feed_quadrature(SignalRole role, Edge edge) {
  int& mine = role == SignalRole::a ? a_ : b_;
  const int other = role == SignalRole::a ? b_ : a_;
  const int new_level = level_of(edge);

  if (mine == new_level) {
    // The same edge twice: the opposite one was lost. Keep the level, drop continuity.
    ++lost_edges_;
    synced_ = false;
    have_previous_ = false;
    return DecodedEdge{DecodeStatus::lost_edge, 0, 0, false};
  }
  const int old_level = mine < 0 ? 1 - new_level : mine;
  mine = new_level;
  if (other < 0) return DecodedEdge{DecodeStatus::syncing, 0, 0, false};

  if (!synced_) {
    // First edge with both levels known: start the unwrapped count in the old quadrant.
    interval_ = role == SignalRole::a ? quadrant(old_level, other) : quadrant(other, old_level);
    synced_ = true;
  }
  if (moves_up(role == SignalRole::a, new_level, other)) {
    ++interval_;
    return finish(interval_, +1);
  }
  const std::int64_t level = interval_;
  --interval_;
  return finish(level, -1);
}

DecodedEdge QuadratureDecoder::feed_single(Edge edge) {
  const int new_level = level_of(edge);
  if (a_ == new_level) {
    ++lost_edges_;
    have_previous_ = false;
    return DecodedEdge{DecodeStatus::lost_edge, 0, 0, false};
  }
  a_ = new_level;
  if (!synced_) {
    // A rising edge is at an even multiple of π going up (or odd going down); start the
    // interval count so that the parity of the first level matches the edge.
    const bool rising = edge == Edge::rising;
    interval_ = direction_ > 0 ? (rising ? -1 : 0) : (rising ? 0 : 1);
    synced_ = true;
  }
  if (direction_ > 0) {
    ++interval_;
    return finish(interval_, +1);
  }
  const std::int64_t level = interval_;
  --interval_;
  return finish(level, -1);
}

}  // namespace rlgc
