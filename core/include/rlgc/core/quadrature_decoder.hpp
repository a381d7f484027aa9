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
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/edge_code.hpp"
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

  /// Whether an edge moves ψ up: from the quadrant table, an A edge does when A's new level
  /// equals B's, a B edge when B's new level differs from A's (`other_level`: the other
  /// comparator's).
  static bool moves_up(bool is_a, int new_level, int other_level) {
    return is_a ? new_level == other_level : new_level != other_level;
  }

  /// The decoder's state through a run of plain crossings (quadrature, in sync, a previous
  /// edge known), for a caller's loop to hold in registers (GyroCompensator::on_edges): step()
  /// decodes an edge that is neither lost nor a reversal exactly as feed() would, and refuses
  /// anything else with the state untouched, for feed() to see.
  struct Run {
    int a = 0;
    int b = 0;
    std::int64_t interval = 0;
    std::int64_t previous_level = 0;

    /// An A or B edge's level; false for a lost edge or a reversal.
    bool step(SignalRole role, Edge edge, std::int64_t& level) {
      const int new_level = edge == Edge::rising ? 1 : 0;
      const bool is_a = role == SignalRole::a;
      // Values, not a reference to a or b: a reference keeps the pair in memory, and the next
      // edge's load of both stalls on this edge's store of one.
      if ((is_a ? a : b) == new_level) return false;
      const bool up = moves_up(is_a, new_level, is_a ? b : a);
      const std::int64_t l = up ? interval + 1 : interval;
      if (l == previous_level) return false;
      a = is_a ? new_level : a;
      b = is_a ? b : new_level;
      interval += up ? 1 : -1;
      previous_level = l;
      level = l;
      return true;
    }

    /// What scan() took: `count` edges, the k-th at level first_level + direction·k.
    struct Stretch {
      std::size_t count = 0;
      std::int64_t first_level = 0;
      int direction = 0;
    };

    /// The longest prefix of codes[0, limit) that step() would take one by one, taken at
    /// once: the edges that continue the present direction of motion. Those follow a cycle
    /// of four codes (up from a == b: b, a, b, a toggling in turn), so they are compared
    /// with it eight bytes at a time; the first that differs (a reversal, a lost edge, a
    /// pick-off) ends the stretch and is left, with the state as step() would leave it.
    Stretch scan(const EdgeCode* codes, std::size_t limit) {
      // After step() or feed() moved ψ up, previous_level == interval; after a move down,
      // previous_level == interval + 1.
      const int direction = previous_level == interval ? 1 : (previous_level == interval + 1 ? -1 : 0);
      if (direction == 0) return Stretch{};
      const bool up = direction > 0;
      // The cycle: which comparator toggles next (up: B when a == b, A otherwise; down the
      // reverse), and the codes of the four edges that bring (a, b) back to itself.
      EdgeCode cycle[4];
      int sa = a;
      int sb = b;
      for (EdgeCode& c : cycle) {
        if ((sa == sb) != up) {
          sa = 1 - sa;
          c = edge_code(SignalRole::a, sa == 1 ? Edge::rising : Edge::falling);
        } else {
          sb = 1 - sb;
          c = edge_code(SignalRole::b, sb == 1 ? Edge::rising : Edge::falling);
        }
      }
      std::size_t n = 0;
      bool ended = false;
      if constexpr (std::endian::native == std::endian::little) {
        std::uint64_t pattern = 0;
        for (int k = 7; k >= 0; --k) pattern = (pattern << 8U) | cycle[k & 3];
        for (; n + 8 <= limit; n += 8) {
          std::uint64_t word = 0;
          std::memcpy(&word, codes + n, sizeof word);
          if (const std::uint64_t differs = word ^ pattern; differs != 0) {
            n += static_cast<std::size_t>(std::countr_zero(differs)) / 8;
            ended = true;
            break;
          }
        }
      }
      if (!ended) {
        while (n < limit && codes[n] == cycle[n & 3]) ++n;
      }
      const Stretch out{n, previous_level + direction, direction};
      if (n == 0) return out;
      // (a, b) after n edges: the cycle's first n mod 4 toggles.
      for (std::size_t k = 0; k < (n & 3); ++k) {
        if (role_of(cycle[k]) == SignalRole::a) {
          a = 1 - a;
        } else {
          b = 1 - b;
        }
      }
      const auto moved = static_cast<std::int64_t>(n) * direction;
      interval += moved;
      previous_level += moved;
      return out;
    }
  };
  /// The run state, when the decoder is in a run (false: feed() the next edge).
  [[nodiscard]] bool begin_run(Run& run) const {
    if (mode_ != DecodeMode::quadrature || !synced_ || !have_previous_ || a_ < 0 || b_ < 0) return false;
    run = Run{a_, b_, interval_, previous_level_};
    return true;
  }
  /// Takes back the state a run of step()s left.
  void end_run(const Run& run) {
    a_ = run.a;
    b_ = run.b;
    interval_ = run.interval;
    previous_level_ = run.previous_level;
  }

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
