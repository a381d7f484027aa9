// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A counter card emulated in-process under umockdev, so tests drive the real libusb code of
// daq/ (enumeration, descriptors, control requests, async bulk streaming, hot-plug, unplug).
// Its "firmware" carries the virtual gyro + card of daq/virtual and speaks the wire protocol
// of docs/usb-protocol.md; faults (lost packets, FIFO overflow, stalls, silence, unplug) are
// injected on request. The usbdevfs side follows ../shared/usb-testing.md: URBs are answered
// from umockdev's ioctl worker thread, and the device node is a FIFO kept writable (POLLOUT,
// what libusb polls for) only while a URB is reapable, so libusb does not spin.
#include <umockdev.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "rlgc/daq/usb/wire_protocol.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace rlgc::test {

/// Order-sensitive digest of an event stream: equal digests mean the same events in the
/// same order (used where keeping every event would cost gigabytes: the soak).
struct EventDigest {
  std::uint64_t count = 0;
  std::uint64_t hash = 0x9E3779B97F4A7C15ULL;
  void add(const CrossingEvent& e);
  friend bool operator==(const EventDigest&, const EventDigest&) = default;
};

struct EmulatedCardOptions {
  std::string serial = "EMU-0001";
  std::uint16_t vendor_id = usb::kDefaultVendorId;
  std::uint16_t product_id = usb::kDefaultProductId;
  usb::CardIdentity identity;   ///< clock_hz and channel_count follow `sim`
  sim::VirtualCardConfig sim;   ///< the gyro(s) on the card; block_s is the packet window
  bool paced = false;           ///< packets go out in wall-clock time, as on a bench
  double heartbeat_s = 0.1;
  std::size_t fifo_packets = 64;  ///< device FIFO; paced and full: overflow
  bool keep_events = true;      ///< keep every sent event (else only the digest)
  int bus = 1;
  int first_devnum = 2;
};

class EmulatedCard {
 public:
  EmulatedCard(UMockdevTestbed* testbed, EmulatedCardOptions options);
  ~EmulatedCard();
  EmulatedCard(const EmulatedCard&) = delete;
  EmulatedCard& operator=(const EmulatedCard&) = delete;

  void plug();    ///< adds the device (a new device number after a replug) and its uevent
  void unplug();  ///< fails URBs in flight with ESHUTDOWN, later calls with ENODEV, removes it
  /// The device node as libusb sees it (for permission tests).
  [[nodiscard]] std::string node_path_in_testbed() const;

  // ---- faults ----
  void drop_packets(unsigned n);   ///< the next n packets are lost on the way (sequence gap)
  void overflow_next_window();     ///< the FIFO overflows: one window's events lost, flagged
  void stall_bulk(unsigned n);     ///< the next n bulk URBs are answered with a STALL
  void go_silent();                ///< stop sending anything, even heartbeats
  void refuse(usb::Request r);     ///< STALL this control request
  void ignore(usb::Request r);     ///< never answer this control request (the host times out)

  // ---- what happened ----
  [[nodiscard]] std::optional<usb::CardConfig> config() const;
  [[nodiscard]] unsigned starts() const;
  [[nodiscard]] unsigned stops() const;
  /// Events that went out on the bus (in a reaped URB), in wire ticks (since START).
  [[nodiscard]] std::vector<CrossingEvent> sent_events() const;
  [[nodiscard]] EventDigest sent_digest() const;
  [[nodiscard]] std::uint64_t packets_sent() const;
  [[nodiscard]] std::uint64_t events_lost() const;  ///< by injected drops and overflows
  /// Blocks until at least `n` events were sent (or `timeout_s`); false on timeout.
  bool wait_sent(std::uint64_t n, double timeout_s) const;

 private:
  struct Urb {
    UMockdevIoctlData* data = nullptr;  // referenced
    bool control = false;
  };

  // One per plug-in: the device node of an earlier plug stays open in libusb after an
  // unplug, and must go on answering ENODEV (and never poll ready) as a dead usbfs node does.
  struct Plug {
    EmulatedCard* card = nullptr;
    unsigned generation = 0;
    UMockdevIoctlBase* handler = nullptr;
    std::string node;
    int fifo_fd = -1;
  };

  static gboolean on_ioctl(UMockdevIoctlBase* base, UMockdevIoctlClient* client, gpointer plug);
  gboolean handle_ioctl(UMockdevIoctlClient* client, unsigned generation);
  void submit_urb(UMockdevIoctlClient* client);
  void reap_urb(UMockdevIoctlClient* client);
  void discard_urb(UMockdevIoctlClient* client);
  /// Answers a control URB in place; false to STALL it.
  bool answer_control(std::uint8_t* setup_and_data, int buffer_length, int& actual_length);
  void update_poll_locked();

  void firmware();
  void queue_window_locked(std::vector<CrossingEvent>& events, Tick close_tick);
  void queue_packet_locked(std::uint16_t flags, std::span<const CrossingEvent> events, Tick close_tick);

  [[nodiscard]] std::string node_path() const;  // /dev/bus/usb/BBB/DDD
  [[nodiscard]] std::string sys_path() const;

  UMockdevTestbed* testbed_;
  EmulatedCardOptions options_;
  std::string root_;
  int devnum_;
  bool plugged_ = false;
  std::vector<std::unique_ptr<Plug>> plugs_;
  unsigned generation_ = 0;  // of the current plug (under mutex_)
  int fifo_fd_ = -1;         // the current plug's FIFO
  bool fifo_blocked_ = false;  // one byte in the 1-page pipe: no POLLOUT

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  bool unplugged_ = false;
  std::deque<Urb> bulk_in_flight_;
  std::deque<std::pair<UMockdevIoctlData*, int>> completed_;  // URB, status to report
  struct ReadyPacket {
    std::vector<std::uint8_t> bytes;
    std::vector<CrossingEvent> events;  // counted as sent once they go out on the bus
  };
  std::deque<ReadyPacket> ready_packets_;  // the device FIFO
  unsigned stall_bulk_ = 0;
  std::vector<std::uint8_t> refused_;
  std::vector<std::uint8_t> ignored_;
  std::deque<UMockdevIoctlData*> control_held_;  // ignored requests, until libusb discards them

  // firmware state (under mutex_)
  bool streaming_ = false;
  bool stop_pending_ = false;
  bool silent_ = false;
  unsigned drop_packets_ = 0;
  bool overflow_window_ = false;
  bool overflow_flag_next_ = false;
  std::uint32_t sequence_ = 0;
  Tick start_tick_ = 0;      // the gyro's tick at START: the wire ticks count from here
  Tick last_sent_tick_ = 0;  // card (wire) time of the last packet sent
  std::optional<usb::CardConfig> config_;
  unsigned starts_ = 0;
  unsigned stops_ = 0;
  std::vector<CrossingEvent> sent_;
  EventDigest digest_;
  std::uint64_t packets_sent_ = 0;
  std::uint64_t events_lost_ = 0;
  std::atomic<bool> quit_{false};
  std::thread firmware_thread_;
};

}  // namespace rlgc::test
