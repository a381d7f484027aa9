// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// PicoQuant PTU time-tagger files as an event source (T2 mode): PicoHarp 300 and the
// HydraHarp / MultiHarp / TimeHarp 260 "generic" T2 records, overflow records included.
//
// Time taggers trigger one edge per input, so a quadrature pair takes four inputs (A rising,
// A falling, B rising, B falling), or two inputs set to capture both edges. `--map` says
// which: "1:A+,2:A-,3:B+,4:B-,5:P+" (P = dither pick-off; a leading "G." picks gyro G,
// default 0). An input without + or - alternates rising, falling, rising, … .
//
// Input numbers: PicoHarp T2 uses its 4-bit channel field as is; the HydraHarp family numbers
// the sync input 0 and its inputs 1 … N (the 6-bit channel field + 1), as PicoQuant's demo
// readers print them. Markers are ignored.
#include <cstdint>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/event_source.hpp"

namespace rlgc::rec {

struct PtuError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PtuInput {
  std::size_t gyro = 0;
  SignalRole role = SignalRole::a;
  std::optional<Edge> edge;  ///< nullopt: both edges, alternating
};

/// Parses "1:A+,2:A-,…"; throws PtuError with the offending item.
std::map<int, PtuInput> parse_ptu_map(const std::string& text);

struct PtuHeader {
  std::uint32_t record_type = 0;
  double resolution_s = 0.0;       ///< MeasDesc_GlobalResolution (the T2 time unit)
  std::uint64_t records = 0;       ///< TTResult_NumberOfRecords
  std::uint64_t data_offset = 0;   ///< first record
  std::string format_name;         ///< e.g. "PicoHarp T2"
  nlohmann::json tags;             ///< every scalar and string tag, for the recording's metadata
};

/// Throws PtuError: not a PTU file, truncated header, missing tags, or an unsupported
/// record type (T3 and unknown types say so by name).
PtuHeader read_ptu_header(std::istream& in, const std::string& name);

class PtuSource final : public EventSource {
 public:
  PtuSource(const std::string& path, std::map<int, PtuInput> map);

  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  bool read(EventBlock& block) override;
  [[nodiscard]] const PtuHeader& header() const { return header_; }
  [[nodiscard]] std::uint64_t unmapped_records() const { return unmapped_; }
  /// Overflow records (a HydraHarp V2 record can stand for many wraps of the time tag).
  [[nodiscard]] std::uint64_t overflows() const { return overflows_; }

 private:
  std::ifstream in_;
  PtuHeader header_;
  std::map<int, PtuInput> map_;
  std::map<int, bool> toggles_;  // both-edge inputs: the next edge is rising?
  SourceInfo info_;
  std::uint64_t records_read_ = 0;
  std::uint64_t time_base_ = 0;  // accumulated overflow periods
  std::uint64_t unmapped_ = 0;
  std::uint64_t overflows_ = 0;
  std::vector<std::uint32_t> buffer_;
};

}  // namespace rlgc::rec
