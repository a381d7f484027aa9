// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/sigrok/sr_metadata.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "rlgc/daq/sigrok/logic_edges.hpp"

namespace rlgc::sigrok {
namespace {

constexpr unsigned kBitsPerByte = 8;

std::string_view trim(std::string_view s) {
  const auto not_space = [](char c) { return c != ' ' && c != '\t' && c != '\r' && c != '\n'; };
  while (!s.empty() && !not_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && !not_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::optional<unsigned long long> parse_unsigned(std::string_view s) {
  s = trim(s);
  unsigned long long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

using Section = std::map<std::string, std::string>;

}  // namespace

double parse_samplerate(std::string_view text) {
  const std::string_view t = trim(text);
  const auto bad = [&] {
    return SigrokError(fmt::format("samplerate '{}' is not a rate (e.g. '1 MHz', '24000000')", text));
  };
  double value = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec != std::errc{} || end == t.data()) throw bad();
  const std::string unit = lower(trim(std::string_view(end, static_cast<std::size_t>(t.data() + t.size() - end))));
  double scale = 0.0;
  if (unit.empty() || unit == "hz") {
    scale = 1.0;
  } else if (unit == "k" || unit == "khz") {
    scale = 1e3;
  } else if (unit == "m" || unit == "mhz") {
    scale = 1e6;
  } else if (unit == "g" || unit == "ghz") {
    scale = 1e9;
  } else {
    throw bad();
  }
  const double hz = value * scale;
  if (!std::isfinite(hz) || !(hz > 0.0)) throw bad();
  return std::round(hz);  // libsigrok keeps samplerates as whole Hz
}

SrMetadata parse_sr_metadata(std::string_view text, const std::string& file) {
  std::map<std::string, Section> sections;
  std::string current;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(text.substr(pos, eol - pos));
    pos = eol + 1;
    if (line.empty() || line.front() == '#' || line.front() == ';') continue;
    if (line.front() == '[') {
      if (line.back() != ']') throw SigrokError(fmt::format("{}: metadata: bad section line '{}'", file, line));
      current = std::string(trim(line.substr(1, line.size() - 2)));
      sections[current];
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) throw SigrokError(fmt::format("{}: metadata: line '{}' is not key=value", file, line));
    if (current.empty()) throw SigrokError(fmt::format("{}: metadata: '{}' before any section", file, line));
    sections[current][std::string(trim(line.substr(0, eq)))] = std::string(trim(line.substr(eq + 1)));
  }

  SrMetadata m;
  if (auto g = sections.find("global"); g != sections.end()) {
    if (auto v = g->second.find("sigrok version"); v != g->second.end()) m.sigrok_version = v->second;
  }
  // The first device with a capture file holds the logic data (libsigrok writes "device 1").
  const Section* device = nullptr;
  std::string device_name;
  for (const auto& [name, keys] : sections) {
    if (name.starts_with("device") && keys.contains("capturefile")) {
      device = &keys;
      device_name = name;
      break;
    }
  }
  if (device == nullptr) {
    throw SigrokError(fmt::format("{}: metadata has no [device N] section with a capturefile: no logic data", file));
  }
  const auto get = [&](const std::string& key) -> std::optional<std::string> {
    const auto it = device->find(key);
    return it == device->end() ? std::nullopt : std::optional<std::string>(it->second);
  };
  m.capturefile = *get("capturefile");
  if (m.capturefile.empty()) throw SigrokError(fmt::format("{}: metadata: [{}] capturefile is empty", file, device_name));
  const auto rate = get("samplerate");
  if (!rate) {
    throw SigrokError(fmt::format("{}: metadata: [{}] has no samplerate: the capture's time base is unknown (give the file a samplerate)", file, device_name));
  }
  try {
    m.samplerate_hz = parse_samplerate(*rate);
  } catch (const SigrokError& e) {
    throw SigrokError(fmt::format("{}: metadata: {}", file, e.what()));
  }
  const auto unitsize = get("unitsize");
  const auto unit = unitsize ? parse_unsigned(*unitsize) : std::nullopt;
  if (!unit || *unit == 0 || *unit > kMaxUnitSize) {
    throw SigrokError(fmt::format("{}: metadata: unitsize {} (bytes per sample) must be 1 to {}", file,
                                  unitsize ? "'" + *unitsize + "'" : std::string("missing"), kMaxUnitSize));
  }
  m.unitsize = static_cast<unsigned>(*unit);
  const auto total = get("total probes");
  const auto probes = total ? parse_unsigned(*total) : std::nullopt;
  if (!probes || *probes == 0) {
    throw SigrokError(fmt::format("{}: metadata: 'total probes' {} must be a channel count", file,
                                  total ? "'" + *total + "'" : std::string("missing")));
  }
  m.total_probes = static_cast<unsigned>(*probes);
  if (m.total_probes > m.unitsize * kBitsPerByte) {
    throw SigrokError(fmt::format("{}: metadata: {} channels do not fit a unitsize of {} byte(s) ({} channels)", file,
                                  m.total_probes, m.unitsize, m.unitsize * kBitsPerByte));
  }
  const unsigned needed = (m.total_probes + kBitsPerByte - 1) / kBitsPerByte;
  if (m.unitsize > needed) {
    throw SigrokError(fmt::format("{}: metadata: unitsize {} bytes is larger than {} channel(s) need ({} byte(s))", file,
                                  m.unitsize, m.total_probes, needed));
  }
  for (const auto& [key, value] : *device) {
    if (!key.starts_with("probe")) continue;
    const auto n = parse_unsigned(std::string_view(key).substr(5));
    if (!n) continue;  // e.g. "probes", not a channel name
    if (*n == 0 || *n > m.total_probes) {
      throw SigrokError(fmt::format("{}: metadata: {} is outside the {} channels the file has", file, key, m.total_probes));
    }
    m.channels.push_back(SrChannel{static_cast<unsigned>(*n - 1), value});
  }
  std::sort(m.channels.begin(), m.channels.end(), [](const SrChannel& a, const SrChannel& b) { return a.index < b.index; });
  return m;
}

}  // namespace rlgc::sigrok
