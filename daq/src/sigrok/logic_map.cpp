// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/sigrok/logic_map.hpp"

#include <algorithm>
#include <charconv>
#include <map>
#include <optional>

#include <fmt/format.h>

namespace rlgc::sigrok {
namespace {

/// Gyros one analyzer can carry (8 channels: two gyros with pick-offs; 16: five).
constexpr std::size_t kMaxGyros = 16;

struct Target {
  std::size_t gyro = 0;
  SignalRole role = SignalRole::a;
};

std::optional<Target> parse_target(std::string_view s) {
  Target t;
  if (const auto dot = s.find('.'); dot != std::string_view::npos) {
    std::size_t g = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + dot, g);
    if (ec != std::errc{} || end != s.data() + dot || dot == 0 || g >= kMaxGyros) return std::nullopt;
    t.gyro = g;
    s.remove_prefix(dot + 1);
  }
  if (s == "A" || s == "a") {
    t.role = SignalRole::a;
  } else if (s == "B" || s == "b") {
    t.role = SignalRole::b;
  } else if (s == "P" || s == "p") {
    t.role = SignalRole::pickoff;
  } else {
    return std::nullopt;
  }
  return t;
}

std::string_view role_name(SignalRole r) { return r == SignalRole::a ? "A" : r == SignalRole::b ? "B" : "P"; }

std::string names_of(const std::vector<SrChannel>& channels) {
  std::string out;
  for (const SrChannel& c : channels) out += fmt::format("{}{} ({})", out.empty() ? "" : ", ", c.name, c.index);
  return out.empty() ? "none" : out;
}

}  // namespace

LogicMap parse_logic_map(std::string_view text, const std::vector<SrChannel>& channels, const std::string& where) {
  std::vector<std::pair<const SrChannel*, Target>> items;
  if (text.empty()) {
    for (const SrChannel& c : channels) {
      if (const auto t = parse_target(c.name)) items.emplace_back(&c, *t);
    }
    if (items.empty()) {
      throw SigrokError(fmt::format("{}: a channel map is needed, e.g. --map {}:A,{}:B (channels: {})", where,
                                    channels.empty() ? "0" : channels[0].name,
                                    channels.size() > 1 ? channels[1].name : "1", names_of(channels)));
    }
  } else {
    std::size_t pos = 0;
    while (pos <= text.size()) {
      const std::size_t comma = std::min(text.find(',', pos), text.size());
      const std::string_view item = text.substr(pos, comma - pos);
      pos = comma + 1;
      const std::size_t colon = item.rfind(':');
      if (colon == std::string_view::npos || colon == 0) {
        throw SigrokError(fmt::format("--map item '{}' must be CHANNEL:[G.]A|B|P (e.g. XA:A)", item));
      }
      const std::string_view name = item.substr(0, colon);
      const auto target = parse_target(item.substr(colon + 1));
      if (!target) {
        throw SigrokError(fmt::format("--map item '{}': '{}' is not a role (A, B or P, optionally G. before it)", item,
                                      item.substr(colon + 1)));
      }
      const SrChannel* found = nullptr;
      for (const SrChannel& c : channels) {
        if (c.name == name) found = &c;
      }
      if (found == nullptr) {  // not a name: an index
        unsigned index = 0;
        const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), index);
        if (ec == std::errc{} && end == name.data() + name.size()) {
          for (const SrChannel& c : channels) {
            if (c.index == index) found = &c;
          }
        }
      }
      if (found == nullptr) {
        throw SigrokError(fmt::format("--map: channel '{}' is not in {} (its channels: {})", name, where, names_of(channels)));
      }
      items.emplace_back(found, *target);
    }
  }

  std::map<std::size_t, GyroChannels> gyros;
  std::map<std::size_t, std::pair<bool, bool>> have;  // A, B seen
  LogicMap m;
  for (const auto& [channel, target] : items) {
    if (std::find(m.bits.begin(), m.bits.end(), channel->index) != m.bits.end()) {
      throw SigrokError(fmt::format("--map: channel '{}' is mapped twice", channel->name));
    }
    GyroChannels& g = gyros[target.gyro];
    auto& [a, b] = have[target.gyro];
    const auto id = static_cast<ChannelId>(channel->index);
    const bool twice = (target.role == SignalRole::a && a) || (target.role == SignalRole::b && b) ||
                       (target.role == SignalRole::pickoff && g.pickoff);
    if (twice) throw SigrokError(fmt::format("--map: gyro {} has two {} channels", target.gyro, role_name(target.role)));
    if (target.role == SignalRole::a) {
      g.a = id;
      a = true;
    } else if (target.role == SignalRole::b) {
      g.b = id;
      b = true;
    } else {
      g.pickoff = id;
    }
    m.bits.push_back(channel->index);
    m.text += fmt::format("{}{}:{}.{}", m.text.empty() ? "" : ",", channel->name, target.gyro, role_name(target.role));
  }
  std::vector<GyroChannels> list;
  for (std::size_t g = 0; g < gyros.size(); ++g) {
    const auto it = gyros.find(g);
    if (it == gyros.end() || !have[g].first || !have[g].second) {
      throw SigrokError(fmt::format("--map: gyro {} needs both an A and a B channel (quadrature)", g));
    }
    list.push_back(it->second);
  }
  m.channels = ChannelMap(std::move(list));
  return m;
}

}  // namespace rlgc::sigrok
