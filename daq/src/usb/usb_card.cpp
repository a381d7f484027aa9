// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/usb/usb_card.hpp"

#include <readerwriterqueue/readerwritercircularbuffer.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "libusb_handles.hpp"

namespace rlgc::usb {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kEventLoopTick = std::chrono::milliseconds(50);
constexpr auto kReadWait = std::chrono::milliseconds(100);
constexpr auto kDeviceRescan = std::chrono::milliseconds(100);
constexpr auto kFinalPacketWait = std::chrono::seconds(1);
constexpr auto kCancelWait = std::chrono::seconds(2);
constexpr unsigned kMaxConsecutiveErrors = 50;
constexpr std::size_t kUsbPacketBytes = 512;  // high-speed bulk max packet size
constexpr std::size_t kMaxEventsPerBlock = 1U << 18U;

enum class HandoffKind : std::uint8_t { data, device_left, link_dead, failed };

struct Handoff {
  std::uint32_t slot = 0;
  std::uint32_t bytes = 0;
  HandoffKind kind = HandoffKind::data;
};

std::string status_name(libusb_transfer_status s) {
  switch (s) {
    case LIBUSB_TRANSFER_COMPLETED: return "completed";
    case LIBUSB_TRANSFER_ERROR: return "transfer error";
    case LIBUSB_TRANSFER_TIMED_OUT: return "timed out";
    case LIBUSB_TRANSFER_CANCELLED: return "cancelled";
    case LIBUSB_TRANSFER_STALL: return "stalled";
    case LIBUSB_TRANSFER_NO_DEVICE: return "device gone";
    case LIBUSB_TRANSFER_OVERFLOW: return "overflow (card sent more than a transfer holds)";
  }
  return "unknown status";
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

struct UsbCard::Impl {
  explicit Impl(UsbCardOptions o)
      : opt(std::move(o)), free_slots(opt.handoff_slots), filled(opt.handoff_slots + 4) {}

  // ---- set-up ---------------------------------------------------------------------------
  void start_event_thread();
  std::unique_ptr<detail::OpenCard> find_card(double wait_s, const std::string& serial);
  void open_and_describe();
  void start_stream();
  void teardown_stream();

  // ---- event thread ---------------------------------------------------------------------
  static void LIBUSB_CALL on_transfer_cb(libusb_transfer* t) { static_cast<Impl*>(t->user_data)->on_transfer(t); }
  static int LIBUSB_CALL on_hotplug_cb(libusb_context*, libusb_device*, libusb_hotplug_event, void* self) {
    static_cast<Impl*>(self)->plug_cv.notify_all();
    return 0;  // stay registered
  }
  void event_loop();
  void on_transfer(libusb_transfer* t);
  void hand_off(const std::uint8_t* data, int length);
  void end_stream_from_usb(HandoffKind kind, std::string why = {});

  // ---- reader thread --------------------------------------------------------------------
  bool read(EventBlock& block);
  void on_end_marker(const Handoff& h, EventBlock& block);
  void end(std::string why);
  [[nodiscard]] std::string where_in_stream() const;

  UsbCardOptions opt;
  detail::ContextPtr ctx;
  std::thread event_thread;
  std::atomic<bool> quit{false};
  libusb_hotplug_callback_handle hotplug = 0;
  bool hotplug_registered = false;
  std::mutex plug_mutex;
  std::condition_variable plug_cv;

  std::unique_ptr<detail::OpenCard> card;
  CardIdentity identity;
  std::string serial;
  SourceInfo info;
  std::optional<PacketDecoder> decoder;

  std::size_t transfer_bytes = 0;
  std::vector<libusb_transfer*> transfers;
  std::vector<std::uint8_t> pool;  // handoff_slots × transfer_bytes
  moodycamel::BlockingReaderWriterCircularBuffer<std::uint32_t> free_slots;  // reader → USB
  moodycamel::BlockingReaderWriterCircularBuffer<Handoff> filled;           // USB → reader
  std::atomic<int> in_flight{0};
  std::atomic<std::uint64_t> loop_passes{0};  // event-loop iterations completed
  std::atomic<bool> streaming{false};
  std::atomic<bool> end_marker_sent{false};
  std::atomic<Clock::rep> last_packet{0};
  std::string failure;  // written before a `failed` marker is pushed, read after it is taken
  unsigned consecutive_errors = 0;  // event thread

  std::atomic<std::uint64_t> transfers_done{0}, host_overruns{0}, stalls{0}, transfer_errors{0};
  std::atomic<std::size_t> max_depth{0};

  bool ended = false;
  std::string end_reason;
  bool stop_requested = false;
  Clock::time_point stop_requested_at;
  unsigned reconnects = 0;
};

// ---- set-up -------------------------------------------------------------------------------

void UsbCard::Impl::start_event_thread() {
  ctx = detail::make_context();
  if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0) {
    hotplug_registered =
        libusb_hotplug_register_callback(ctx.get(),
                                         static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED |
                                                                           LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
                                         LIBUSB_HOTPLUG_NO_FLAGS, opt.vendor_id, opt.product_id,
                                         LIBUSB_HOTPLUG_MATCH_ANY, on_hotplug_cb, this, &hotplug) == 0;
  }
  event_thread = std::thread([this] { event_loop(); });
}

std::unique_ptr<detail::OpenCard> UsbCard::Impl::find_card(double wait_s, const std::string& want) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
  const std::string ids = fmt::format("{:04x}:{:04x}", opt.vendor_id, opt.product_id);
  for (;;) {
    std::vector<std::string> other_serials;
    std::string busy;
    std::vector<libusb_device*> devices = detail::matching_devices(ctx.get(), opt.vendor_id, opt.product_id);
    try {
      for (libusb_device* dev : devices) {
        std::unique_ptr<detail::OpenCard> c;
        try {
          c = std::make_unique<detail::OpenCard>(dev);
        } catch (const UsbError& e) {
          if (e.kind() == UsbErrorKind::busy) {
            busy = e.what();
            continue;
          }
          if (e.kind() == UsbErrorKind::no_card) continue;  // gone while we looked
          throw;  // access denied will not change by waiting
        }
        const std::string s = c->serial();
        if (want.empty() || s == want) {
          detail::unref_all(devices);
          return c;
        }
        other_serials.push_back(s.empty() ? "(no serial)" : s);
      }
    } catch (...) {
      detail::unref_all(devices);
      throw;
    }
    detail::unref_all(devices);
    if (Clock::now() >= deadline) {
      if (!busy.empty()) throw UsbError(UsbErrorKind::busy, busy);
      if (!want.empty() && !other_serials.empty()) {
        throw UsbError(UsbErrorKind::no_card, fmt::format("no counter card with serial {} ({} found: {})", want, ids,
                                                          fmt::join(other_serials, ", ")));
      }
      throw UsbError(UsbErrorKind::no_card,
                     want.empty() ? fmt::format("no counter card ({}) is connected", ids)
                                  : fmt::format("no counter card with serial {} ({}) is connected", want, ids));
    }
    std::unique_lock lock(plug_mutex);
    plug_cv.wait_until(lock, std::min(deadline, Clock::now() + kDeviceRescan));
  }
}

void UsbCard::Impl::open_and_describe() {
  card = find_card(opt.wait_for_card_s, opt.serial);
  identity = card->identity();
  serial = card->serial();
  ChannelMap channels = opt.channels;
  if (channels.gyro_count() == 0) {
    if (identity.channel_count % 3 == 0) {
      channels = ChannelMap::sequential(identity.channel_count / 3U, true);
    } else if (identity.channel_count % 2 == 0) {
      channels = ChannelMap::sequential(identity.channel_count / 2U, false);
    } else {
      throw UsbError(UsbErrorKind::protocol,
                     fmt::format("the card at {} has {} channels: give the channel map (which channels are A, B, "
                                 "pick-off)", card->location(), identity.channel_count));
    }
  }
  if (channels.channel_count() > identity.channel_count) {
    throw UsbError(UsbErrorKind::protocol, fmt::format("the channel map uses {} channels but the card at {} has {}",
                                                       channels.channel_count(), card->location(),
                                                       identity.channel_count));
  }
  info.kind = "usb";
  info.identity = serial.empty() ? card->location() : serial;
  info.clock = CardClock{identity.clock_hz};
  info.channels = channels;
  info.gyro_serials.clear();
  for (std::size_t g = 0; g < channels.gyro_count(); ++g) info.gyro_serials.push_back(fmt::format("{}/g{}", info.identity, g));
  decoder.emplace(identity.channel_count);

  // One card packet per transfer (the card ends each with a short packet), rounded up to
  // whole USB packets.
  const std::size_t packet_bytes = kPacketHeaderBytes + kRecordBytes * identity.max_records_per_packet;
  transfer_bytes = (packet_bytes + kUsbPacketBytes - 1) / kUsbPacketBytes * kUsbPacketBytes;
  pool.assign(opt.handoff_slots * transfer_bytes, 0);
  for (std::uint32_t s = 0; s < opt.handoff_slots; ++s) (void)free_slots.try_enqueue(s);
}

void UsbCard::Impl::start_stream() {
  CardConfig config = CardConfig::all_edges(identity.channel_count);
  if (!opt.thresholds.empty()) {
    if (opt.thresholds.size() != identity.channel_count) {
      throw UsbError(UsbErrorKind::protocol, fmt::format("{} thresholds given for a card with {} channels",
                                                         opt.thresholds.size(), identity.channel_count));
    }
    config.thresholds = opt.thresholds;
  }
  card->configure(config);
  for (unsigned i = 0; i < opt.transfers_in_flight; ++i) {
    libusb_transfer* t = libusb_alloc_transfer(0);
    if (t == nullptr) throw UsbError(UsbErrorKind::io, "libusb could not allocate a transfer");
    transfers.push_back(t);
    auto* buffer = static_cast<unsigned char*>(std::malloc(transfer_bytes));
    if (buffer == nullptr) throw UsbError(UsbErrorKind::io, "out of memory for USB transfers");
    libusb_fill_bulk_transfer(t, card->handle(), kBulkInEndpoint, buffer, static_cast<int>(transfer_bytes),
                              on_transfer_cb, this, 0);
    t->flags = LIBUSB_TRANSFER_FREE_BUFFER;
  }
  consecutive_errors = 0;
  end_marker_sent = false;
  // The watchdog runs as soon as `streaming` is set: give it a fresh start first.
  last_packet = Clock::now().time_since_epoch().count();
  streaming = true;
  for (libusb_transfer* t : transfers) {
    ++in_flight;
    if (const int r = libusb_submit_transfer(t); r != 0) {
      --in_flight;
      streaming = false;
      throw UsbError(r == LIBUSB_ERROR_NO_DEVICE ? UsbErrorKind::no_card : UsbErrorKind::io,
                     fmt::format("cannot queue a bulk transfer to the card at {}: {}", card->location(),
                                 libusb_strerror(r)));
    }
  }
  card->start();
  last_packet = Clock::now().time_since_epoch().count();
}

void UsbCard::Impl::teardown_stream() {
  streaming = false;
  for (libusb_transfer* t : transfers) (void)libusb_cancel_transfer(t);
  const auto deadline = Clock::now() + kCancelWait;
  while (in_flight.load() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // in_flight drops inside the last callback, while libusb is still finishing that transfer
  // on the event thread: wait until the event loop has come back round before freeing
  // transfers or closing the handle under it.
  const std::uint64_t pass = loop_passes.load();
  libusb_interrupt_event_handler(ctx.get());
  while (loop_passes.load() <= pass && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (in_flight.load() == 0 && loop_passes.load() > pass) {
    for (libusb_transfer* t : transfers) libusb_free_transfer(t);
  }  // else leak them rather than free memory libusb may still write (a wedged host stack)
  transfers.clear();
  in_flight = 0;
}

// ---- event thread ---------------------------------------------------------------------------

void UsbCard::Impl::event_loop() {
  const auto link_timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.link_timeout_s));
  while (!quit.load()) {
    timeval tv{0, static_cast<suseconds_t>(std::chrono::microseconds(kEventLoopTick).count())};
    (void)libusb_handle_events_timeout_completed(ctx.get(), &tv, nullptr);
    ++loop_passes;
    if (streaming.load() && !end_marker_sent.load()) {
      const Clock::time_point last{Clock::duration(last_packet.load())};
      if (Clock::now() - last > link_timeout) end_stream_from_usb(HandoffKind::link_dead);
    }
  }
}

void UsbCard::Impl::end_stream_from_usb(HandoffKind kind, std::string why) {
  streaming = false;  // callbacks stop resubmitting; the reader cancels what is left
  if (end_marker_sent.exchange(true)) return;
  if (kind == HandoffKind::failed) failure = std::move(why);
  (void)filled.try_enqueue(Handoff{0, 0, kind});  // room is reserved for it
}

void UsbCard::Impl::hand_off(const std::uint8_t* data, int length) {
  std::uint32_t slot = 0;
  if (!free_slots.try_dequeue(slot)) {
    ++host_overruns;  // the reader is behind: this packet is lost, its sequence number shows it
    return;
  }
  std::copy_n(data, length, pool.data() + std::size_t{slot} * transfer_bytes);
  (void)filled.try_enqueue(Handoff{slot, static_cast<std::uint32_t>(length), HandoffKind::data});
  const std::size_t depth = filled.size_approx();
  if (depth > max_depth.load(std::memory_order_relaxed)) max_depth.store(depth, std::memory_order_relaxed);
}

void UsbCard::Impl::on_transfer(libusb_transfer* t) {
  switch (t->status) {
    case LIBUSB_TRANSFER_COMPLETED:
      consecutive_errors = 0;
      last_packet = Clock::now().time_since_epoch().count();
      ++transfers_done;
      if (t->actual_length > 0 && streaming.load()) hand_off(t->buffer, t->actual_length);
      break;
    case LIBUSB_TRANSFER_CANCELLED:
      --in_flight;
      return;
    case LIBUSB_TRANSFER_NO_DEVICE:
      --in_flight;
      end_stream_from_usb(HandoffKind::device_left);
      return;
    case LIBUSB_TRANSFER_STALL:
      ++stalls;
      ++consecutive_errors;
      (void)libusb_clear_halt(t->dev_handle, kBulkInEndpoint);
      break;
    default:
      ++transfer_errors;
      ++consecutive_errors;
      break;
  }
  if (consecutive_errors > kMaxConsecutiveErrors) {
    --in_flight;
    end_stream_from_usb(HandoffKind::failed, fmt::format("the bulk stream failed {} times in a row ({})",
                                                         consecutive_errors, status_name(t->status)));
    return;
  }
  if (!streaming.load()) {
    --in_flight;
    return;
  }
  if (const int r = libusb_submit_transfer(t); r != 0) {
    --in_flight;
    if (r == LIBUSB_ERROR_NO_DEVICE) {
      end_stream_from_usb(HandoffKind::device_left);
    } else {
      end_stream_from_usb(HandoffKind::failed, fmt::format("re-queueing a bulk transfer failed: {}", libusb_strerror(r)));
    }
  }
}

// ---- reader thread --------------------------------------------------------------------------

std::string UsbCard::Impl::where_in_stream() const {
  return fmt::format("{:.3f} s card time, {} events delivered", info.clock.seconds(decoder->last_tick()),
                     decoder->stats().events);
}

void UsbCard::Impl::end(std::string why) {
  ended = true;
  end_reason = std::move(why);
  teardown_stream();
}

void UsbCard::Impl::on_end_marker(const Handoff& h, EventBlock& block) {
  const std::string who = fmt::format("card {}", info.identity);
  switch (h.kind) {
    case HandoffKind::device_left: {
      if (opt.reconnect_s > 0.0 && !stop_requested) {
        const auto gone_at = Clock::now();
        const Tick last = decoder->last_tick();
        teardown_stream();
        card.reset();
        try {
          card = find_card(opt.reconnect_s, serial);
          const CardIdentity again = card->identity();
          if (again.clock_hz != identity.clock_hz || again.channel_count != identity.channel_count) {
            throw UsbError(UsbErrorKind::protocol, "a different card came back (clock or channels differ)");
          }
          start_stream();
          decoder->restart_stream(static_cast<Tick>(seconds_since(gone_at) * identity.clock_hz) + 1, block);
          ++reconnects;
          return;
        } catch (const UsbError& e) {
          card.reset();
          end(fmt::format("{} unplugged at {:.3f} s card time and not back within {:g} s ({}); every event received "
                          "before was delivered ({})",
                          who, info.clock.seconds(last), opt.reconnect_s, e.what(), decoder->stats().events));
          return;
        }
      }
      end(fmt::format("{} unplugged at {}; every event received was delivered", who, where_in_stream()));
      card.reset();
      return;
    }
    case HandoffKind::link_dead:
      end(fmt::format("{}: no packet for {:g} s, not even a heartbeat: link dead at {}", who, opt.link_timeout_s,
                      where_in_stream()));
      return;
    case HandoffKind::failed:
      end(fmt::format("{}: {} at {}", who, failure, where_in_stream()));
      return;
    case HandoffKind::data:
      return;
  }
}

bool UsbCard::Impl::read(EventBlock& block) {
  block.clear();
  if (ended) return false;
  Handoff h;
  bool got = filled.wait_dequeue_timed(h, kReadWait);
  while (got) {
    if (h.kind == HandoffKind::data) {
      decoder->feed(std::span<const std::uint8_t>(pool.data() + std::size_t{h.slot} * transfer_bytes, h.bytes), block);
      (void)free_slots.try_enqueue(h.slot);
    } else {
      on_end_marker(h, block);
      if (ended) return true;
    }
    if (block.events.size() >= kMaxEventsPerBlock) break;
    got = filled.try_dequeue(h);
  }
  if (stop_requested) {
    if (decoder->stats().saw_last_packet) {
      end(fmt::format("stopped at {}", where_in_stream()));
    } else if (Clock::now() - stop_requested_at > kFinalPacketWait) {
      end(fmt::format("stopped at {} (the card sent no final packet within 1 s)", where_in_stream()));
    }
  }
  return true;
}

// ---- UsbCard ------------------------------------------------------------------------------

UsbCard::UsbCard(UsbCardOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  if (impl_->opt.transfers_in_flight == 0 || impl_->opt.handoff_slots < impl_->opt.transfers_in_flight) {
    throw std::invalid_argument("UsbCard: need at least one transfer and as many hand-off slots as transfers");
  }
  impl_->start_event_thread();
  try {
    impl_->open_and_describe();
    impl_->start_stream();
  } catch (...) {
    impl_->teardown_stream();
    impl_->card.reset();
    impl_->quit = true;
    impl_->event_thread.join();
    throw;
  }
}

UsbCard::~UsbCard() {
  Impl& s = *impl_;
  if (s.card && !s.ended) (void)s.card->stop();
  s.teardown_stream();
  s.card.reset();
  if (s.hotplug_registered) libusb_hotplug_deregister_callback(s.ctx.get(), s.hotplug);
  s.quit = true;
  if (s.event_thread.joinable()) s.event_thread.join();
}

const SourceInfo& UsbCard::info() const { return impl_->info; }
bool UsbCard::read(EventBlock& block) { return impl_->read(block); }

bool UsbCard::request_stop() {
  Impl& s = *impl_;
  if (s.ended || s.stop_requested) return !s.ended;
  s.stop_requested = true;
  s.stop_requested_at = Clock::now();
  if (!s.card || !s.card->stop()) s.end(fmt::format("stopped at {} (the card did not take STOP)", s.where_in_stream()));
  return true;
}

const CardIdentity& UsbCard::identity() const { return impl_->identity; }
const std::string& UsbCard::end_reason() const { return impl_->end_reason; }

UsbCardStats UsbCard::stats() const {
  const Impl& s = *impl_;
  UsbCardStats st;
  st.decoder = s.decoder ? s.decoder->stats() : DecoderStats{};
  st.transfers = s.transfers_done.load();
  st.host_overruns = s.host_overruns.load();
  st.max_handoff_depth = s.max_depth.load();
  st.stalls = s.stalls.load();
  st.transfer_errors = s.transfer_errors.load();
  st.reconnects = s.reconnects;
  return st;
}

}  // namespace rlgc::usb
