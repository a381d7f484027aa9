// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc devices: the acquisition devices connected now, what they say they are, and whether
// this user may open them.
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/session/devices.hpp"
#include "rlgc/session/source_spec.hpp"

namespace rlgc::cli {
namespace {

struct DevicesOptions {
  std::string usb_id = session::usb_id_string(defaults::kUsbVendorId, defaults::kUsbProductId);
  std::string json_path;
};

void run_devices(const DevicesOptions& o) {
  session::UsbOptions usb;
  session::parse_usb_id(o.usb_id, "--usb-id", usb.vendor_id, usb.product_id);
  auto json = open_json("--json", o.json_path);
  const std::vector<session::DeviceListing> devices = session::list_devices(usb);
  nlohmann::json out = nlohmann::json::array();
  if (devices.empty()) fmt::print("no counter card ({}) is connected\n", o.usb_id);
  for (const session::DeviceListing& d : devices) {
    nlohmann::json j = {{"kind", d.kind}, {"location", d.location}, {"accessible", d.accessible}};
    if (d.problem.empty()) {
      j["serial"] = d.serial;
      j["source"] = d.source;
      j["firmware"] = d.firmware;
      j["clock_hz"] = d.clock_hz;
      j["channels"] = d.channels;
      j["timestamp_bits"] = d.timestamp_bits;
      fmt::print("{}  serial {}  firmware {}  clock {:g} MHz  {} channels  access: yes\n", d.location,
                 d.serial.empty() ? "(none)" : d.serial, d.firmware, d.clock_hz / 1e6, d.channels);
    } else {
      j["problem"] = d.problem;
      fmt::print("{}  access: {}\n", d.location, d.accessible ? "yes, but " + d.problem : "no: " + d.problem);
    }
    out.push_back(j);
  }
  // Logic analyzers through libsigrok (docs/sigrok.md), the demo device among them.
  for (const session::DeviceListing& d : session::list_sigrok_devices()) {
    fmt::print("logic analyzer  {}  --source {}{}\n", d.location, d.source,
               d.channels > 0 ? fmt::format("  {} logic channels", d.channels) : std::string());
    out.push_back({{"kind", d.kind}, {"location", d.location}, {"source", d.source}, {"channels", d.channels}, {"accessible", true}});
  }
  if (json) json->write(out);
}

}  // namespace

void register_devices(CLI::App& app) {
  auto o = std::make_shared<DevicesOptions>();
  CLI::App* sub = app.add_subcommand(
      "devices",
      "List connected counter cards (serial, firmware, clock, and whether you may open them) and sigrok logic analyzers");
  sub->add_option("--usb-id", o->usb_id, "the card's USB VID:PID (hex)")->capture_default_str();
  sub->add_option("--json", o->json_path, "write the list as JSON to this file");
  sub->callback([o] { run_devices(*o); });
}

}  // namespace rlgc::cli
