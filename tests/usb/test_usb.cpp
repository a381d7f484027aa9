// SPDX-License-Identifier: GPL-3.0-or-later
// The USB backend (daq/usb) against the emulated card (tests/usb) under umockdev: the real
// libusb code path from enumeration to unplug. Run by ctest under umockdev-wrapper.
#include <gtest/gtest.h>
#include "support/command_run.hpp"

#include <linux/capability.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <filesystem>
#include <memory>
#include <thread>

#include "rlgc/daq/usb/card_listing.hpp"
#include "rlgc/daq/usb/usb_card.hpp"
#include "rlgc/replay/recording_reader.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "usb/emulated_card.hpp"

namespace rlgc {
namespace {

using test::EmulatedCard;
using test::EmulatedCardOptions;
using Clock = std::chrono::steady_clock;

EmulatedCardOptions card_options(const std::string& serial, double sim_s = 1.0) {
  EmulatedCardOptions o;
  o.serial = serial;
  o.sim.duration_s = sim_s;
  o.sim.seed = 7;
  return o;
}

/// What a session read from a source: every event and gap in order.
struct Received {
  std::vector<CrossingEvent> events;
  std::vector<StreamGap> gaps;
  bool ended = false;
};

using EachBlock = std::function<void(const EventBlock&)>;
using Done = std::function<bool(const Received&, const EventBlock& last)>;

/// Reads into `r` until `done`, the source ended, or `timeout_s` passed; `each` (optional)
/// sees every block.
void read_into(EventSource& source, Received& r, const Done& done, double timeout_s, const EachBlock& each = {}) {
  EventBlock block;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < deadline && !done(r, block)) {
    if (!source.read(block)) {
      r.ended = true;
      return;
    }
    if (each) each(block);
    r.events.insert(r.events.end(), block.events.begin(), block.events.end());
    r.gaps.insert(r.gaps.end(), block.gaps.begin(), block.gaps.end());
  }
}

/// Until `events` events arrived.
Received read_until(EventSource& source, std::size_t events, double timeout_s, const EachBlock& each = {}) {
  Received r;
  read_into(source, r, [&](const Received& got, const EventBlock&) { return got.events.size() >= events; },
            timeout_s, each);
  return r;
}

/// Until the source has delivered card time `t_s`.
void read_until_card_time(EventSource& source, Received& r, double t_s, double timeout_s) {
  read_into(source, r,
            [&](const Received&, const EventBlock& last) {
              return source.info().clock.seconds(last.complete_until_tick) >= t_s;
            },
            timeout_s);
}

/// Until the source ends.
void read_to_end(EventSource& source, Received& r, double timeout_s, const EachBlock& each = {}) {
  read_into(source, r, [](const Received&, const EventBlock&) { return false; }, timeout_s, each);
}

/// All events of the virtual card the emulator carries, straight from the simulator.
std::vector<CrossingEvent> simulated(const sim::VirtualCardConfig& config) {
  sim::VirtualCard card(config);
  std::vector<CrossingEvent> all;
  EventBlock b;
  while (card.read(b)) all.insert(all.end(), b.events.begin(), b.events.end());
  return all;
}

class UsbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    (void)prctl(PR_SET_TIMERSLACK, 1);  // the preload sleeps after every ioctl
    testbed_ = umockdev_testbed_new();
    ASSERT_TRUE(umockdev_in_mock_environment()) << "run this binary under umockdev-wrapper";
  }
  void TearDown() override {
    cards_.clear();
    g_clear_object(&testbed_);
  }
  EmulatedCard& add(EmulatedCardOptions o, bool plug = true) {
    cards_.push_back(std::make_unique<EmulatedCard>(testbed_, std::move(o)));
    if (plug) cards_.back()->plug();
    return *cards_.back();
  }

  UMockdevTestbed* testbed_ = nullptr;
  std::vector<std::unique_ptr<EmulatedCard>> cards_;
};

TEST_F(UsbTest, ListsEveryCardWithItsIdentity) {
  auto a = card_options("EMU-A");
  auto b = card_options("EMU-B");
  b.first_devnum = 5;
  b.identity.firmware_version = 0x0203;
  b.sim.gyros.resize(3);
  add(a);
  add(b);
  const auto cards = usb::list_cards();
  ASSERT_EQ(cards.size(), 2U);
  const auto& second = cards[0].serial == "EMU-B" ? cards[0] : cards[1];
  const auto& first = cards[0].serial == "EMU-B" ? cards[1] : cards[0];
  EXPECT_EQ(first.serial, "EMU-A");
  EXPECT_TRUE(first.accessible);
  EXPECT_TRUE(first.problem.empty()) << first.problem;
  EXPECT_EQ(first.identity.channel_count, 3);
  EXPECT_DOUBLE_EQ(first.identity.clock_hz, 100e6);
  EXPECT_EQ(second.identity.firmware_string(), "2.3");
  EXPECT_EQ(second.identity.channel_count, 9);
  EXPECT_NE(second.location.find("device 5"), std::string::npos) << second.location;
}

TEST_F(UsbTest, OpensTheRequestedSerialAndConfiguresIt) {
  add(card_options("EMU-A"));
  auto bo = card_options("EMU-B");
  bo.first_devnum = 3;
  EmulatedCard& b = add(bo);
  usb::UsbCardOptions o;
  o.serial = "EMU-B";
  usb::UsbCard card(o);
  EXPECT_EQ(card.info().kind, "usb");
  EXPECT_EQ(card.info().identity, "EMU-B");
  EXPECT_EQ(card.info().channels.gyro_count(), 1U);
  EXPECT_TRUE(card.info().channels.gyros()[0].pickoff.has_value());
  EXPECT_EQ(b.starts(), 1U);
  ASSERT_TRUE(b.config().has_value());
  EXPECT_EQ(*b.config(), usb::CardConfig::all_edges(3));
  EXPECT_EQ(cards_[0]->starts(), 0U);
}

TEST_F(UsbTest, NamesASerialThatIsNotThere) {
  add(card_options("EMU-A"));
  usb::UsbCardOptions o;
  o.serial = "NOPE";
  try {
    usb::UsbCard card(o);
    FAIL() << "opened a card that is not there";
  } catch (const usb::UsbError& e) {
    EXPECT_EQ(e.kind(), usb::UsbErrorKind::no_card);
    EXPECT_NE(std::string(e.what()).find("NOPE"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("EMU-A"), std::string::npos) << e.what();
  }
}

TEST_F(UsbTest, NoCardIsAClearError) {
  try {
    usb::UsbCard card(usb::UsbCardOptions{});
    FAIL() << "opened a card that is not there";
  } catch (const usb::UsbError& e) {
    EXPECT_EQ(e.kind(), usb::UsbErrorKind::no_card);
    EXPECT_STREQ(e.what(), "no counter card (1209:4c47) is connected");
  }
  EXPECT_TRUE(usb::list_cards().empty());
}

TEST_F(UsbTest, WaitsForACardToBePluggedIn) {
  EmulatedCard& card = add(card_options("EMU-LATE"), false);
  std::thread plugger([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    card.plug();
  });
  usb::UsbCardOptions o;
  o.wait_for_card_s = 10.0;
  const auto t0 = Clock::now();
  usb::UsbCard usb_card(o);
  plugger.join();
  EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(250));
  EXPECT_EQ(usb_card.info().identity, "EMU-LATE");
}

TEST_F(UsbTest, StreamsExactlyWhatTheCardSent) {
  auto o = card_options("EMU-A", 1.0);
  EmulatedCard& emu = add(o);
  const std::vector<CrossingEvent> truth = simulated(o.sim);
  ASSERT_GT(truth.size(), 100000U);
  usb::UsbCard card(usb::UsbCardOptions{});
  const Received r = read_until(card, truth.size(), 60.0);
  EXPECT_FALSE(r.ended) << card.end_reason();
  EXPECT_TRUE(r.gaps.empty());
  EXPECT_EQ(emu.sent_events(), truth);  // the emulator's firmware sends the simulation as is
  ASSERT_EQ(r.events.size(), truth.size());
  EXPECT_TRUE(r.events == truth);
  const usb::UsbCardStats st = card.stats();
  EXPECT_EQ(st.decoder.lost_packets, 0U);
  EXPECT_EQ(st.decoder.bad_packets, 0U);
  EXPECT_EQ(st.host_overruns, 0U);
  EXPECT_GT(st.transfers, 10U);
  EXPECT_DOUBLE_EQ(card.info().clock.rate_hz, o.sim.clock_hz);
}

TEST_F(UsbTest, HeartbeatsKeepAnIdleLinkAlive) {
  auto o = card_options("EMU-IDLE", 0.05);  // the gyro stops after 50 ms; the card ticks on
  o.paced = true;
  add(o);
  usb::UsbCard card(usb::UsbCardOptions{});  // link declared dead after 1 s without a packet
  Received r;
  EventBlock block;
  const auto until = Clock::now() + std::chrono::milliseconds(1500);
  while (Clock::now() < until && card.read(block)) {}
  EXPECT_TRUE(card.end_reason().empty()) << card.end_reason();
  EXPECT_GE(card.stats().decoder.heartbeats, 10U);
}

// Faults are injected while the stream runs, so these cards are paced as on a bench: unpaced,
// the whole stream may already sit in the device FIFO and the host's hand-off ring when the
// fault is asked for (it then lands on the idle heartbeats), and an unpaced card can outrun
// a test thread that copies every event (host overrun: more lost packets than injected).
constexpr double kFaultStream_s = 1.0;

TEST_F(UsbTest, LostPacketsBecomeAMarkedGap) {
  auto o = card_options("EMU-A", kFaultStream_s);
  o.paced = true;
  EmulatedCard& emu = add(o);
  usb::UsbCard card(usb::UsbCardOptions{});
  Received r = read_until(card, 20000, 30.0);
  emu.drop_packets(3);
  read_until_card_time(card, r, o.sim.duration_s, 60.0);
  const auto sent = emu.sent_events();
  EXPECT_GT(emu.events_lost(), 0U);
  EXPECT_EQ(card.stats().decoder.lost_packets, 3U);
  ASSERT_EQ(r.gaps.size(), 1U);
  EXPECT_LT(r.gaps[0].from_tick, r.gaps[0].to_tick);
  // What arrived is exactly what was sent; nothing from the lost packets is invented.
  EXPECT_TRUE(r.events == sent);
  EXPECT_EQ(r.events.size() + emu.events_lost(), simulated(o.sim).size());
  for (const CrossingEvent& e : r.events) {
    EXPECT_FALSE(e.tick > r.gaps[0].from_tick && e.tick < r.gaps[0].to_tick);
  }
}

TEST_F(UsbTest, DeviceOverflowBecomesAMarkedGap) {
  auto o = card_options("EMU-A", kFaultStream_s);
  o.paced = true;
  EmulatedCard& emu = add(o);
  usb::UsbCard card(usb::UsbCardOptions{});
  Received r = read_until(card, 20000, 30.0);
  emu.overflow_next_window();  // takes effect behind what the device FIFO already holds
  Received rest;
  read_until_card_time(card, rest, o.sim.duration_s, 60.0);
  EXPECT_EQ(card.stats().decoder.overflows, 1U);
  EXPECT_EQ(card.stats().decoder.lost_packets, 0U);
  ASSERT_EQ(rest.gaps.size(), 1U);
  EXPECT_GT(emu.events_lost(), 0U);
  // The gap covers the lost window: ~10 ms of card time at 100 MHz.
  EXPECT_GE(rest.gaps[0].to_tick - rest.gaps[0].from_tick, 500000U);
}

TEST_F(UsbTest, StallsAreClearedWithoutLoss) {
  auto o = card_options("EMU-A", 0.5);
  EmulatedCard& emu = add(o);
  const auto truth = simulated(o.sim);
  emu.stall_bulk(3);
  usb::UsbCard card(usb::UsbCardOptions{});
  const Received r = read_until(card, truth.size(), 60.0);
  EXPECT_EQ(card.stats().stalls, 3U);
  EXPECT_TRUE(r.gaps.empty());
  ASSERT_EQ(r.events.size(), truth.size()) << card.end_reason();
  EXPECT_TRUE(r.events == truth);
}

TEST_F(UsbTest, UnplugMidStreamClosesTheRecordingIntact) {
  auto o = card_options("EMU-A", 5.0);
  o.paced = true;
  EmulatedCard& emu = add(o);
  const std::string path = (std::filesystem::temp_directory_path() / "rlgc_test_unplug.rlg").string();
  Received r;
  {
    usb::UsbCard card(usb::UsbCardOptions{});
    rec::RecordingMetadata meta;
    meta.source_kind = "usb";
    meta.channels = card.info().channels;
    meta.gyros.resize(meta.channels.gyro_count());
    rec::RecordingWriter writer(path, meta, card.info().clock);
    auto record = [&](const EventBlock& b) { ASSERT_TRUE(writer.push(b)); };
    r = read_until(card, 50000, 30.0, record);
    std::thread unplugger([&] { emu.unplug(); });
    read_to_end(card, r, 10.0, record);
    unplugger.join();
    EXPECT_TRUE(r.ended);
    EXPECT_NE(card.end_reason().find("card EMU-A unplugged at"), std::string::npos) << card.end_reason();
    EXPECT_NE(card.end_reason().find("every event received was delivered"), std::string::npos);
    EXPECT_EQ(card.end_reason().find('\n'), std::string::npos);
    const rec::WriterStats st = writer.close();
    EXPECT_EQ(st.events_written, r.events.size());
    EXPECT_EQ(st.events_dropped, 0U);
  }
  // Everything the card sent before the unplug arrived and is in the closed file.
  const auto sent = emu.sent_events();
  EXPECT_EQ(r.events, sent);
  rec::RecordingReader reader(path);
  std::vector<CrossingEvent> in_file;
  while (auto chunk = reader.next()) in_file.insert(in_file.end(), chunk->events.begin(), chunk->events.end());
  EXPECT_TRUE(reader.diagnostics().clean_end) << reader.diagnostics().end_reason;
  EXPECT_EQ(reader.diagnostics().chunks_bad, 0U);
  EXPECT_EQ(in_file, r.events);
  std::filesystem::remove(path);
}

TEST_F(UsbTest, ReconnectsAfterAReplug) {
  auto o = card_options("EMU-A", 10.0);
  o.paced = true;
  EmulatedCard& emu = add(o);
  usb::UsbCardOptions uo;
  uo.reconnect_s = 10.0;
  usb::UsbCard card(uo);
  Received r = read_until(card, 50000, 30.0);
  const std::size_t before = r.events.size();
  std::thread replug([&] {
    emu.unplug();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    emu.plug();
  });
  const Received after = read_until(card, 100000, 30.0);
  replug.join();
  EXPECT_FALSE(after.ended) << card.end_reason();
  EXPECT_EQ(card.stats().reconnects, 1U);
  EXPECT_EQ(emu.starts(), 2U);
  ASSERT_EQ(after.gaps.size(), 1U);
  // The timeline goes on after the gap: the gap spans at least the 300 ms off the bus.
  EXPECT_GE(after.gaps[0].to_tick - after.gaps[0].from_tick, 25'000'000U);
  ASSERT_FALSE(after.events.empty());
  EXPECT_GE(after.events.front().tick, r.events.back().tick);
  EXPECT_GT(before, 0U);
}

TEST_F(UsbTest, ASilentLinkIsDeclaredDead) {
  auto o = card_options("EMU-A", 5.0);
  o.paced = true;
  EmulatedCard& emu = add(o);
  usb::UsbCard card(usb::UsbCardOptions{});
  Received r = read_until(card, 10000, 30.0);
  emu.go_silent();
  const auto t0 = Clock::now();
  read_to_end(card, r, 10.0);
  const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(r.ended);
  EXPECT_NE(card.end_reason().find("link dead"), std::string::npos) << card.end_reason();
  EXPECT_GE(waited, 0.9);
  EXPECT_LT(waited, 3.0);
}

TEST_F(UsbTest, ARefusedRequestIsNamed) {
  EmulatedCard& emu = add(card_options("EMU-A"));
  emu.refuse(usb::Request::set_config);
  try {
    usb::UsbCard card(usb::UsbCardOptions{});
    FAIL() << "a card that refused its configuration was taken";
  } catch (const usb::UsbError& e) {
    EXPECT_EQ(e.kind(), usb::UsbErrorKind::protocol);
    EXPECT_NE(std::string(e.what()).find("refused SET_CONFIG (STALL)"), std::string::npos) << e.what();
  }
}

TEST_F(UsbTest, ACardThatDoesNotAnswerTimesOutByName) {
  EmulatedCard& emu = add(card_options("EMU-A"));
  emu.ignore(usb::Request::get_identity);
  const auto t0 = Clock::now();
  try {
    usb::UsbCard card(usb::UsbCardOptions{});
    FAIL() << "a card that never answered was taken";
  } catch (const usb::UsbError& e) {
    EXPECT_EQ(e.kind(), usb::UsbErrorKind::io);
    EXPECT_NE(std::string(e.what()).find("did not answer GET_IDENTITY within 1000 ms"), std::string::npos) << e.what();
  }
  EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(900));
}

TEST_F(UsbTest, StopDeliversEverythingUpToTheLastPacket) {
  auto o = card_options("EMU-A", 5.0);
  o.paced = true;
  EmulatedCard& emu = add(o);
  usb::UsbCard card(usb::UsbCardOptions{});
  Received r = read_until(card, 30000, 30.0);
  EXPECT_TRUE(card.request_stop());
  read_to_end(card, r, 10.0);
  EXPECT_TRUE(r.ended);
  EXPECT_EQ(emu.stops(), 1U);
  EXPECT_NE(card.end_reason().find("stopped at"), std::string::npos) << card.end_reason();
  EXPECT_EQ(card.end_reason().find("no final packet"), std::string::npos) << card.end_reason();
  EXPECT_TRUE(card.stats().decoder.saw_last_packet);
  EXPECT_EQ(r.events, emu.sent_events());
}

/// Drops CAP_DAC_OVERRIDE (and read-search) from this thread's effective set, so that root
/// meets file permissions as an ordinary user does; restores them on destruction.
class WithoutFileOverride {
 public:
  WithoutFileOverride() {
    header_.version = _LINUX_CAPABILITY_VERSION_3;
    if (syscall(SYS_capget, &header_, saved_) != 0) return;
    __user_cap_data_struct reduced[2] = {saved_[0], saved_[1]};
    reduced[0].effective &= ~((1U << CAP_DAC_OVERRIDE) | (1U << CAP_DAC_READ_SEARCH));
    active_ = syscall(SYS_capset, &header_, reduced) == 0;
  }
  ~WithoutFileOverride() {
    if (active_) (void)syscall(SYS_capset, &header_, saved_);
  }

 private:
  __user_cap_header_struct header_{};
  __user_cap_data_struct saved_[2]{};
  bool active_ = false;
};

TEST_F(UsbTest, PermissionDeniedNamesTheUdevRule) {
  EmulatedCard& emu = add(card_options("EMU-A"));
  ASSERT_EQ(::chmod(emu.node_path_in_testbed().c_str(), 0), 0);
  {
    WithoutFileOverride as_ordinary_user;
    try {
      usb::UsbCard card(usb::UsbCardOptions{});
      FAIL() << "opened a card without permission";
    } catch (const usb::UsbError& e) {
      EXPECT_EQ(e.kind(), usb::UsbErrorKind::access_denied);
      EXPECT_NE(std::string(e.what()).find("70-rlgc-counter-card.rules"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("permission denied"), std::string::npos) << e.what();
    }
    const auto cards = usb::list_cards();
    ASSERT_EQ(cards.size(), 1U);
    EXPECT_FALSE(cards[0].accessible);
    EXPECT_NE(cards[0].problem.find("udev"), std::string::npos);
  }
  ASSERT_EQ(::chmod(emu.node_path_in_testbed().c_str(), 0666), 0);
}

// A functional soak: one minute of three 34 cm gyros paced in real time through the
// emulated card and the real libusb path, every event compared by digest.
TEST_F(UsbTest, SoakOneMinuteThreeGyrosNoLoss) {
  constexpr double kSoak_s = 60.0;
  auto o = card_options("EMU-SOAK", kSoak_s);
  sim::GyroParams g;
  g.perimeter_m = 0.34;
  o.sim.gyros.assign(3, g);
  o.paced = true;
  o.keep_events = false;
  EmulatedCard& emu = add(o);
  usb::UsbCard card(usb::UsbCardOptions{});
  test::EventDigest got;
  std::uint64_t gaps = 0;
  EventBlock block;
  const auto deadline = Clock::now() + std::chrono::duration<double>(kSoak_s + 30.0);
  while (Clock::now() < deadline && card.info().clock.seconds(block.complete_until_tick) < kSoak_s + 0.2) {
    ASSERT_TRUE(card.read(block)) << card.end_reason();
    for (const CrossingEvent& e : block.events) got.add(e);
    gaps += block.gaps.size();
  }
  const test::EventDigest sent = emu.sent_digest();
  const usb::UsbCardStats st = card.stats();
  std::printf("soak: %.0f s, %llu events (%.2f M/s), %llu transfers, max hand-off depth %zu of 256\n", kSoak_s,
              static_cast<unsigned long long>(got.count), static_cast<double>(got.count) / kSoak_s / 1e6,
              static_cast<unsigned long long>(st.transfers), st.max_handoff_depth);
  EXPECT_GT(got.count, static_cast<std::uint64_t>(1.0e6 * kSoak_s));
  EXPECT_EQ(got, sent);
  EXPECT_EQ(gaps, 0U);
  EXPECT_EQ(emu.events_lost(), 0U);
  EXPECT_EQ(st.decoder.lost_packets + st.decoder.overflows + st.host_overruns, 0U);
}

// ---- the rlgc command against the emulated card ------------------------------------------
// A child `rlgc` under the umockdev preload sees this process's testbed (UMOCKDEV_DIR is
// inherited) and talks to the emulator through umockdev's ioctl socket, as it would to a card.

using CommandRun = rlgc::test::CommandRun;

CommandRun run_rlgc(const std::string& args) {
  // verify_asan_link_order: in sanitizer builds the preload comes before the ASan runtime.
  return rlgc::test::run_command(
      "LD_PRELOAD=libumockdev-preload.so.0 ASAN_OPTIONS=verify_asan_link_order=0 " + std::string(RLGC_BINARY) + " " + args);
}

TEST_F(UsbTest, DevicesListsTheCardForTheUser) {
  auto o = card_options("EMU-CLI");
  o.identity.firmware_version = 0x0105;
  add(o);
  const CommandRun r = run_rlgc("devices");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("serial EMU-CLI  firmware 1.5  clock 100 MHz  3 channels  access: yes"), std::string::npos)
      << r.output;
}

TEST_F(UsbTest, BenchRecordsACardSessionAndEndsCleanlyOnUnplug) {
  auto o = card_options("EMU-CLI", 30.0);
  o.paced = true;
  EmulatedCard& emu = add(o);
  const std::string dir = std::filesystem::temp_directory_path().string();
  const std::string rlg = dir + "/rlgc_test_usb_bench.rlg";
  const std::string json_path = dir + "/rlgc_test_usb_bench.json";
  CommandRun r;
  std::thread bench([&] {
    r = run_rlgc("bench --source usb:EMU-CLI --reconnect 0 --quiet --output " + rlg + " --json " + json_path);
  });
  ASSERT_TRUE(emu.wait_sent(300000, 20.0));  // about 1 s of the gyro
  emu.unplug();
  bench.join();
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("source        usb card EMU-CLI (firmware 1.0, 100 MHz, 3 channels)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("card EMU-CLI unplugged at"), std::string::npos) << r.output;
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  // Every event the card sent was compensated and recorded.
  EXPECT_EQ(j["events"].get<std::uint64_t>(), emu.sent_digest().count);
  EXPECT_EQ(j["recording"]["events_written"], j["events"]);
  EXPECT_EQ(j["usb"]["lost_packets"], 0);
  EXPECT_GT(j["gyros"][0]["turnarounds_estimated"].get<int>(), 500);
  rec::RecordingReader reader(rlg);
  while (reader.next()) {
  }
  EXPECT_TRUE(reader.diagnostics().clean_end) << reader.diagnostics().end_reason;
  EXPECT_EQ(reader.metadata().source_kind, "usb");
  std::filesystem::remove(rlg);
  std::filesystem::remove(json_path);
}

}  // namespace
}  // namespace rlgc
