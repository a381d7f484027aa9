// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/ptu_source.hpp"

#include <array>
#include <cstring>
#include <sstream>

#include <fmt/format.h>

namespace rlgc::rec {
namespace {

// Tag types of the PTU header (PicoQuant's file format documentation).
constexpr std::uint32_t kTyEmpty8 = 0xFFFF0008;
constexpr std::uint32_t kTyBool8 = 0x00000008;
constexpr std::uint32_t kTyInt8 = 0x10000008;
constexpr std::uint32_t kTyBitSet64 = 0x11000008;
constexpr std::uint32_t kTyColor8 = 0x12000008;
constexpr std::uint32_t kTyFloat8 = 0x20000008;
constexpr std::uint32_t kTyTDateTime = 0x21000008;
constexpr std::uint32_t kTyFloat8Array = 0x2001FFFF;
constexpr std::uint32_t kTyAnsiString = 0x4001FFFF;
constexpr std::uint32_t kTyWideString = 0x4002FFFF;
constexpr std::uint32_t kTyBinaryBlob = 0xFFFFFFFF;

// Record types.
constexpr std::uint32_t kPicoHarpT2 = 0x00010203;
constexpr std::uint32_t kPicoHarpT3 = 0x00010303;
constexpr std::uint32_t kHydraHarpV1T2 = 0x00010204;
constexpr std::uint32_t kHydraHarpV1T3 = 0x00010304;
constexpr std::uint32_t kHydraHarpV2T2 = 0x01010204;
constexpr std::uint32_t kHydraHarpV2T3 = 0x01010304;
constexpr std::uint32_t kTimeHarp260NT2 = 0x00010205;
constexpr std::uint32_t kTimeHarp260PT2 = 0x00010206;
constexpr std::uint32_t kGenericT2 = 0x00010207;  // MultiHarp and later
constexpr std::uint32_t kTimeHarp260NT3 = 0x00010305;
constexpr std::uint32_t kTimeHarp260PT3 = 0x00010306;
constexpr std::uint32_t kGenericT3 = 0x00010307;

// Overflow periods of the T2 formats, in time units.
constexpr std::uint64_t kPicoHarpWrap = 210698240;
constexpr std::uint64_t kHydraV1Wrap = 33552000;
constexpr std::uint64_t kHydraV2Wrap = 33554432;

/// Sanity bound on variable-length tag data.
constexpr std::int64_t kMaxTagData = 64LL << 20;
constexpr std::size_t kRecordsPerBlock = 1U << 16U;

std::string format_name(std::uint32_t t) {
  switch (t) {
    case kPicoHarpT2: return "PicoHarp T2";
    case kHydraHarpV1T2: return "HydraHarp V1 T2";
    case kHydraHarpV2T2: return "HydraHarp V2 T2";
    case kTimeHarp260NT2: return "TimeHarp 260 N T2";
    case kTimeHarp260PT2: return "TimeHarp 260 P T2";
    case kGenericT2: return "MultiHarp/generic T2";
    case kPicoHarpT3: return "PicoHarp T3";
    case kHydraHarpV1T3: return "HydraHarp V1 T3";
    case kHydraHarpV2T3: return "HydraHarp V2 T3";
    case kTimeHarp260NT3: return "TimeHarp 260 N T3";
    case kTimeHarp260PT3: return "TimeHarp 260 P T3";
    case kGenericT3: return "MultiHarp/generic T3";
    default: return fmt::format("unknown (0x{:08X})", t);
  }
}

bool is_t2(std::uint32_t t) {
  return t == kPicoHarpT2 || t == kHydraHarpV1T2 || t == kHydraHarpV2T2 || t == kTimeHarp260NT2 ||
         t == kTimeHarp260PT2 || t == kGenericT2;
}

}  // namespace

std::map<int, PtuInput> parse_ptu_map(const std::string& text) {
  std::map<int, PtuInput> map;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    auto bad = [&] { return PtuError(fmt::format("--map: '{}' is not INPUT:[GYRO.]A|B|P[+|-]", item)); };
    if (colon == std::string::npos || colon == 0) throw bad();
    int input = 0;
    try {
      std::size_t used = 0;
      input = std::stoi(item.substr(0, colon), &used);
      if (used != colon || input < 0 || input > 64) throw bad();
    } catch (const std::logic_error&) {
      throw bad();
    }
    std::string rest = item.substr(colon + 1);
    PtuInput in;
    if (const auto dot = rest.find('.'); dot != std::string::npos) {
      try {
        in.gyro = static_cast<std::size_t>(std::stoul(rest.substr(0, dot)));
      } catch (const std::logic_error&) {
        throw bad();
      }
      if (in.gyro > 15) throw bad();
      rest = rest.substr(dot + 1);
    }
    if (rest.empty()) throw bad();
    switch (rest[0]) {
      case 'A': in.role = SignalRole::a; break;
      case 'B': in.role = SignalRole::b; break;
      case 'P': in.role = SignalRole::pickoff; break;
      default: throw bad();
    }
    if (rest.size() == 2 && rest[1] == '+') in.edge = Edge::rising;
    else if (rest.size() == 2 && rest[1] == '-') in.edge = Edge::falling;
    else if (rest.size() != 1) throw bad();
    if (!map.emplace(input, in).second) throw PtuError(fmt::format("--map: input {} is mapped twice", input));
  }
  if (map.empty()) throw PtuError("--map: no inputs mapped");
  return map;
}

PtuHeader read_ptu_header(std::istream& in, const std::string& name) {
  std::array<char, 16> magic{};
  in.read(magic.data(), magic.size());
  if (!in || std::memcmp(magic.data(), "PQTTTR\0\0", 8) != 0) {
    throw PtuError(fmt::format("{}: not a PicoQuant PTU file", name));
  }
  PtuHeader h;
  h.tags = nlohmann::json::object();
  bool have_type = false;
  bool have_resolution = false;
  for (int n = 0;; ++n) {
    std::array<char, 32> ident{};
    std::int32_t idx = 0;
    std::uint32_t type = 0;
    std::array<std::uint8_t, 8> value{};
    in.read(ident.data(), ident.size());
    in.read(reinterpret_cast<char*>(&idx), 4);
    in.read(reinterpret_cast<char*>(&type), 4);
    in.read(reinterpret_cast<char*>(value.data()), 8);
    if (!in) throw PtuError(fmt::format("{}: truncated PTU header (in tag {})", name, n));
    std::string id(ident.data(), strnlen(ident.data(), ident.size()));
    if (idx >= 0) id += fmt::format("({})", idx);
    std::int64_t as_int = 0;
    std::memcpy(&as_int, value.data(), 8);
    double as_double = 0.0;
    std::memcpy(&as_double, value.data(), 8);
    const std::string bare(ident.data(), strnlen(ident.data(), ident.size()));
    if (bare == "Header_End") break;
    switch (type) {
      case kTyEmpty8: break;
      case kTyBool8: h.tags[id] = as_int != 0; break;
      case kTyInt8:
      case kTyBitSet64:
      case kTyColor8: h.tags[id] = as_int; break;
      case kTyFloat8:
      case kTyTDateTime: h.tags[id] = as_double; break;
      case kTyAnsiString:
      case kTyWideString:
      case kTyFloat8Array:
      case kTyBinaryBlob: {
        if (as_int < 0 || as_int > kMaxTagData) throw PtuError(fmt::format("{}: corrupt PTU tag '{}'", name, id));
        std::string data(static_cast<std::size_t>(as_int), '\0');
        in.read(data.data(), as_int);
        if (!in) throw PtuError(fmt::format("{}: truncated PTU header (in tag '{}')", name, id));
        if (type == kTyAnsiString) h.tags[id] = std::string(data.c_str());
        break;
      }
      default: throw PtuError(fmt::format("{}: unknown PTU tag type 0x{:08X} in '{}'", name, type, id));
    }
    if (bare == "TTResultFormat_TTTRRecType") {
      h.record_type = static_cast<std::uint32_t>(as_int);
      have_type = true;
    } else if (bare == "TTResult_NumberOfRecords") {
      h.records = static_cast<std::uint64_t>(std::max<std::int64_t>(as_int, 0));
    } else if (bare == "MeasDesc_GlobalResolution") {
      h.resolution_s = as_double;
      have_resolution = true;
    }
  }
  h.data_offset = static_cast<std::uint64_t>(in.tellg());
  if (!have_type) throw PtuError(fmt::format("{}: PTU header has no record type", name));
  h.format_name = format_name(h.record_type);
  if (!is_t2(h.record_type)) {
    throw PtuError(fmt::format("{}: record type {} is not supported (rlgc reads T2 mode: PicoHarp, "
                               "HydraHarp V1/V2, TimeHarp 260, MultiHarp)", name, h.format_name));
  }
  if (!have_resolution || !(h.resolution_s > 0.0)) {
    throw PtuError(fmt::format("{}: PTU header has no usable MeasDesc_GlobalResolution", name));
  }
  return h;
}

PtuSource::PtuSource(const std::string& path, std::map<int, PtuInput> map) : map_(std::move(map)) {
  in_.open(path, std::ios::binary);
  if (!in_) throw PtuError(fmt::format("{}: cannot open", path));
  header_ = read_ptu_header(in_, path);
  std::size_t gyros = 0;
  bool pickoff = false;
  for (const auto& [input, m] : map_) {
    gyros = std::max(gyros, m.gyro + 1);
    pickoff = pickoff || m.role == SignalRole::pickoff;
    if (!m.edge) toggles_[input] = true;
  }
  info_.kind = "ptu";
  info_.identity = fmt::format("{} ({})", path, header_.format_name);
  info_.clock = CardClock{1.0 / header_.resolution_s};
  info_.channels = ChannelMap::sequential(gyros, pickoff);
  for (std::size_t g = 0; g < gyros; ++g) info_.gyro_serials.push_back(fmt::format("PTU-{}", g));
}

bool PtuSource::read(EventBlock& block) {
  block.clear();
  if (header_.records > 0 && records_read_ >= header_.records) return false;
  std::size_t want = kRecordsPerBlock;
  if (header_.records > 0) want = static_cast<std::size_t>(std::min<std::uint64_t>(want, header_.records - records_read_));
  buffer_.resize(want);
  in_.read(reinterpret_cast<char*>(buffer_.data()), static_cast<std::streamsize>(want * 4));
  const auto got = static_cast<std::size_t>(in_.gcount()) / 4;
  if (got == 0) return false;
  records_read_ += got;
  const std::size_t per_gyro = info_.channels.gyros().empty() ? 2 : (info_.channels.gyros()[0].pickoff ? 3 : 2);
  const bool picoharp = header_.record_type == kPicoHarpT2;
  const bool v1 = header_.record_type == kHydraHarpV1T2;
  for (std::size_t i = 0; i < got; ++i) {
    const std::uint32_t r = buffer_[i];
    int input = -1;
    std::uint64_t time = 0;
    if (picoharp) {
      const auto channel = static_cast<int>(r >> 28U);
      const std::uint32_t tag = r & 0x0FFFFFFFU;
      if (channel == 0xF) {
        if ((tag & 0xFU) == 0) {
          time_base_ += kPicoHarpWrap;
          ++overflows_;
        }
        continue;  // markers: ignored
      }
      input = channel;
      time = time_base_ + tag;
    } else {
      const bool special = (r >> 31U) != 0;
      const auto channel = static_cast<int>((r >> 25U) & 0x3FU);
      const std::uint32_t tag = r & 0x01FFFFFFU;
      if (special && channel == 0x3F) {
        time_base_ += v1 || tag == 0 ? (v1 ? kHydraV1Wrap : kHydraV2Wrap) : kHydraV2Wrap * tag;
        ++overflows_;
        continue;
      }
      if (special && channel != 0) continue;  // markers
      input = special ? 0 : channel + 1;       // sync is input 0
      time = time_base_ + tag;
    }
    const auto it = map_.find(input);
    if (it == map_.end()) {
      ++unmapped_;
      continue;
    }
    const PtuInput& m = it->second;
    Edge edge = Edge::rising;
    if (m.edge) {
      edge = *m.edge;
    } else {
      bool& next_rising = toggles_[input];
      edge = next_rising ? Edge::rising : Edge::falling;
      next_rising = !next_rising;
    }
    const ChannelId base = static_cast<ChannelId>(m.gyro * per_gyro);
    const ChannelId ch = m.role == SignalRole::a   ? base
                         : m.role == SignalRole::b ? static_cast<ChannelId>(base + 1)
                                                   : static_cast<ChannelId>(base + 2);
    block.events.push_back(CrossingEvent{time, ch, edge});
  }
  block.complete_until_tick = time_base_;
  return true;
}

}  // namespace rlgc::rec
