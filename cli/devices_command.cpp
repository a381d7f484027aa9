// rlgc devices: the counter cards connected now, what they say they are, and whether this
// user may open them.
#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "json_file.hpp"
#include "rlgc/daq/usb/card_listing.hpp"
#include "rlgc/daq/usb/usb_error.hpp"
#include "source_spec.hpp"

namespace rlgc::cli {
namespace {

struct DevicesOptions {
  std::string usb_id = "1209:4c47";
  std::string json_path;
};

void run_devices(const DevicesOptions& o) {
  std::uint16_t vid = 0;
  std::uint16_t pid = 0;
  parse_usb_id(o.usb_id, "--usb-id", vid, pid);
  auto json = open_json("--json", o.json_path);
  std::vector<usb::CardListing> cards;
  try {
    cards = usb::list_cards(vid, pid);
  } catch (const usb::UsbError& e) {
    throw std::runtime_error(e.what());
  }
  nlohmann::json out = nlohmann::json::array();
  if (cards.empty()) fmt::print("no counter card ({}) is connected\n", o.usb_id);
  for (const usb::CardListing& c : cards) {
    nlohmann::json j = {{"location", c.location}, {"accessible", c.accessible}};
    if (c.problem.empty()) {
      j["serial"] = c.serial;
      j["firmware"] = c.identity.firmware_string();
      j["clock_hz"] = c.identity.clock_hz;
      j["channels"] = c.identity.channel_count;
      j["timestamp_bits"] = c.identity.timestamp_bits;
      fmt::print("{}  serial {}  firmware {}  clock {:g} MHz  {} channels  access: yes\n", c.location,
                 c.serial.empty() ? "(none)" : c.serial, c.identity.firmware_string(), c.identity.clock_hz / 1e6,
                 c.identity.channel_count);
    } else {
      j["problem"] = c.problem;
      fmt::print("{}  access: {}\n", c.location, c.accessible ? "yes, but " + c.problem : "no: " + c.problem);
    }
    out.push_back(j);
  }
  if (json) json->write(out);
}

}  // namespace

void register_devices(CLI::App& app) {
  auto o = std::make_shared<DevicesOptions>();
  CLI::App* sub = app.add_subcommand(
      "devices", "List connected counter cards: serial, firmware, clock, and whether you may open them");
  sub->add_option("--usb-id", o->usb_id, "the card's USB VID:PID (hex)")->capture_default_str();
  sub->add_option("--json", o->json_path, "write the list as JSON to this file");
  sub->callback([o] { run_devices(*o); });
}

}  // namespace rlgc::cli
