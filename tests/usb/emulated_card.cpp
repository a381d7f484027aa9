// SPDX-License-Identifier: GPL-3.0-or-later
#include "emulated_card.hpp"

#include <fcntl.h>
#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

namespace rlgc::test {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kPipeBytes = 4096;  // one page: a single byte in it clears POLLOUT

// Standard requests the card answers on endpoint 0.
constexpr std::uint8_t kStdDeviceIn = 0x80;
constexpr std::uint8_t kGetDescriptor = 0x06;
constexpr std::uint8_t kStringDescriptor = 0x03;
constexpr std::uint8_t kDeviceDescriptor = 0x01;
constexpr std::size_t kSetupBytes = 8;
constexpr std::uint16_t kLangEnglishUs = 0x0409;

std::vector<std::uint8_t> device_descriptor(std::uint16_t vid, std::uint16_t pid) {
  return {0x12, 0x01, 0x00, 0x02, 0x00, 0x00, 0x00, 0x40,
          static_cast<std::uint8_t>(vid & 0xFF), static_cast<std::uint8_t>(vid >> 8),
          static_cast<std::uint8_t>(pid & 0xFF), static_cast<std::uint8_t>(pid >> 8),
          0x00, 0x01, 0x01, 0x02, 0x03, 0x01};
}

std::vector<std::uint8_t> descriptors(std::uint16_t vid, std::uint16_t pid) {
  std::vector<std::uint8_t> d = device_descriptor(vid, pid);
  const std::vector<std::uint8_t> config = {
      0x09, 0x02, 0x19, 0x00, 0x01, 0x01, 0x00, 0x80, 0x32,              // configuration, 25 bytes
      0x09, 0x04, 0x00, 0x00, 0x01, usb::kInterfaceClass, usb::kInterfaceSubclass,
      usb::kInterfaceProtocol, 0x00,                                     // vendor interface
      0x07, 0x05, usb::kBulkInEndpoint, 0x02, 0x00, 0x02, 0x00};          // bulk IN, 512 bytes
  d.insert(d.end(), config.begin(), config.end());
  return d;
}

std::vector<std::uint8_t> string_descriptor(const std::string& s) {
  std::vector<std::uint8_t> d = {static_cast<std::uint8_t>(2 + 2 * s.size()), kStringDescriptor};
  for (char c : s) {
    d.push_back(static_cast<std::uint8_t>(c));
    d.push_back(0);
  }
  return d;
}

std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x ^= x >> 30U;
  x *= 0xBF58476D1CE4E5B9ULL;
  x ^= x >> 27U;
  x *= 0x94D049BB133111EBULL;
  x ^= x >> 31U;
  return x;
}

}  // namespace

void EventDigest::add(const CrossingEvent& e) {
  ++count;
  hash = mix(hash ^ mix(e.tick ^ (std::uint64_t{e.channel} << 48U) ^ (std::uint64_t{e.edge == Edge::rising} << 63U)));
}

EmulatedCard::EmulatedCard(UMockdevTestbed* testbed, EmulatedCardOptions options)
    : testbed_(testbed), options_(std::move(options)), devnum_(options_.first_devnum) {
  gchar* root = umockdev_testbed_get_root_dir(testbed_);
  root_ = root;
  g_free(root);
  options_.identity.clock_hz = options_.sim.clock_hz;
  options_.identity.channel_count = static_cast<std::uint16_t>(3 * options_.sim.gyros.size());
  firmware_thread_ = std::thread([this] { firmware(); });
}

EmulatedCard::~EmulatedCard() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  changed_.notify_all();
  firmware_thread_.join();
  if (plugged_) unplug();
  for (auto& p : plugs_) {
    umockdev_testbed_detach_ioctl(testbed_, p->node.c_str(), nullptr);
    g_clear_object(&p->handler);
    if (p->fifo_fd >= 0) ::close(p->fifo_fd);
  }
  std::lock_guard lock(mutex_);
  for (auto& [d, status] : completed_) g_object_unref(d);
  completed_.clear();
  for (UMockdevIoctlData* d : control_held_) g_object_unref(d);
  control_held_.clear();
}

std::string EmulatedCard::node_path() const { return fmt::format("/dev/bus/usb/{:03}/{:03}", options_.bus, devnum_); }
// The port stays the same across a replug; the device number does not.
std::string EmulatedCard::sys_path() const {
  return fmt::format("/sys/devices/pci0000:00/usb{}/{}-{}", options_.bus, options_.bus, options_.first_devnum - 1);
}
std::string EmulatedCard::node_path_in_testbed() const { return root_ + node_path(); }

void EmulatedCard::plug() {
  if (plugged_) throw std::logic_error("EmulatedCard::plug: already plugged");
  auto plug = std::make_unique<Plug>();
  plug->card = this;
  plug->node = node_path();
  {
    // Ready before the device exists: libusb opens it as soon as umockdev announces it.
    std::lock_guard lock(mutex_);
    plug->generation = ++generation_;
    unplugged_ = false;
    fifo_blocked_ = false;
  }
  plug->handler = umockdev_ioctl_base_new();
  g_signal_connect(plug->handler, "handle-ioctl", G_CALLBACK(&EmulatedCard::on_ioctl), plug.get());
  GError* error = nullptr;
  if (!umockdev_testbed_attach_ioctl(testbed_, plug->node.c_str(), plug->handler, &error)) {
    const std::string why = error != nullptr ? error->message : "unknown";
    g_clear_error(&error);
    throw std::runtime_error("attach_ioctl failed: " + why);
  }
  Plug& current = *plug;
  plugs_.push_back(std::move(plug));
  std::string hex;
  for (std::uint8_t b : descriptors(options_.vendor_id, options_.product_id)) hex += fmt::format("{:02x}", b);
  const std::string dev = fmt::format(
      "P: {}\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: DEVNAME={}\n"
      "E: BUSNUM={:03}\nE: DEVNUM={:03}\nE: MAJOR=189\nE: MINOR={}\n"
      "A: busnum={}\\n\nA: devnum={}\\n\nA: speed=480\\n\nA: bConfigurationValue=1\\n\nH: descriptors={}\n",
      sys_path().substr(4), node_path(), options_.bus, devnum_,
      (options_.bus - 1) * 128 + devnum_ - 1, options_.bus, devnum_, hex);
  {
    const std::string node = node_path_in_testbed();
    std::filesystem::create_directories(std::filesystem::path(node).parent_path());
    ::unlink(node.c_str());
    if (::mkfifo(node.c_str(), 0666) != 0) throw std::runtime_error("mkfifo " + node + ": " + std::strerror(errno));
    ::chmod(node.c_str(), 0666);
  }
  if (!umockdev_testbed_add_from_string(testbed_, dev.c_str(), &error)) {
    const std::string why = error != nullptr ? error->message : "unknown";
    g_clear_error(&error);
    throw std::runtime_error("add_from_string failed: " + why);
  }
  // No N: line: umockdev would make the node a regular file (always ready for poll). The
  // node is a FIFO made before the device is announced, whose writability the emulator
  // controls.
  const std::string node = node_path_in_testbed();
  current.fifo_fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (current.fifo_fd < 0) throw std::runtime_error("open fifo: " + std::string(std::strerror(errno)));
  (void)::fcntl(current.fifo_fd, F_SETPIPE_SZ, kPipeBytes);
  {
    std::lock_guard lock(mutex_);
    fifo_fd_ = current.fifo_fd;
    update_poll_locked();
  }
  plugged_ = true;
  umockdev_testbed_uevent(testbed_, sys_path().c_str(), "add");
}

void EmulatedCard::unplug() {
  if (!plugged_) return;
  {
    std::lock_guard lock(mutex_);
    unplugged_ = true;
    streaming_ = false;
    ready_packets_.clear();
    update_poll_locked();
  }
  changed_.notify_all();
  // Let libusb reap the failed URBs before the node and the ioctl socket go away.
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if ((bulk_in_flight_.empty() && completed_.empty()) || Clock::now() > deadline) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  umockdev_testbed_uevent(testbed_, sys_path().c_str(), "remove");
  umockdev_testbed_remove_device(testbed_, sys_path().c_str());
  {
    std::lock_guard lock(mutex_);
    for (Urb& u : bulk_in_flight_) g_object_unref(u.data);
    bulk_in_flight_.clear();
    for (auto& [d, status] : completed_) g_object_unref(d);
    completed_.clear();
    // The node stays open in libusb until it closes the handle: keep it never ready.
    if (!fifo_blocked_) {
      const std::uint8_t b = 0;
      (void)::write(fifo_fd_, &b, 1);
    }
    fifo_fd_ = -1;
    fifo_blocked_ = false;
  }
  plugged_ = false;
  ++devnum_;  // a replugged device gets a new address
}

// ---- faults and observation ---------------------------------------------------------------

void EmulatedCard::drop_packets(unsigned n) { std::lock_guard l(mutex_); drop_packets_ += n; }
void EmulatedCard::overflow_next_window() { std::lock_guard l(mutex_); overflow_window_ = true; }
void EmulatedCard::stall_bulk(unsigned n) { std::lock_guard l(mutex_); stall_bulk_ += n; }
void EmulatedCard::go_silent() { std::lock_guard l(mutex_); silent_ = true; }
void EmulatedCard::refuse(usb::Request r) { std::lock_guard l(mutex_); refused_.push_back(static_cast<std::uint8_t>(r)); }
void EmulatedCard::ignore(usb::Request r) { std::lock_guard l(mutex_); ignored_.push_back(static_cast<std::uint8_t>(r)); }
std::optional<usb::CardConfig> EmulatedCard::config() const { std::lock_guard l(mutex_); return config_; }
unsigned EmulatedCard::starts() const { std::lock_guard l(mutex_); return starts_; }
unsigned EmulatedCard::stops() const { std::lock_guard l(mutex_); return stops_; }
std::vector<CrossingEvent> EmulatedCard::sent_events() const { std::lock_guard l(mutex_); return sent_; }
EventDigest EmulatedCard::sent_digest() const { std::lock_guard l(mutex_); return digest_; }
std::uint64_t EmulatedCard::packets_sent() const { std::lock_guard l(mutex_); return packets_sent_; }
std::uint64_t EmulatedCard::events_lost() const { std::lock_guard l(mutex_); return events_lost_; }

bool EmulatedCard::wait_sent(std::uint64_t n, double timeout_s) const {
  std::unique_lock l(mutex_);
  return changed_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return digest_.count >= n; });
}

// ---- usbdevfs -----------------------------------------------------------------------------

void EmulatedCard::update_poll_locked() {
  if (fifo_fd_ < 0) return;
  const bool reapable = !completed_.empty() || (!bulk_in_flight_.empty() && (unplugged_ || !ready_packets_.empty() || stall_bulk_ > 0));
  if (reapable && fifo_blocked_) {
    std::uint8_t b = 0;
    if (::read(fifo_fd_, &b, 1) == 1) fifo_blocked_ = false;
  } else if (!reapable && !fifo_blocked_) {
    const std::uint8_t b = 0;
    if (::write(fifo_fd_, &b, 1) == 1) fifo_blocked_ = true;
  }
}

gboolean EmulatedCard::on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer plug) {
  const auto* p = static_cast<const Plug*>(plug);
  return p->card->handle_ioctl(client, p->generation);
}

gboolean EmulatedCard::handle_ioctl(UMockdevIoctlClient* client, unsigned generation) {
  const gulong request = umockdev_ioctl_client_get_request(client);
  {
    std::lock_guard lock(mutex_);
    const bool reap = request == USBDEVFS_REAPURBNDELAY || request == USBDEVFS_REAPURB;
    if (generation != generation_ || (unplugged_ && !reap)) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
  }
  switch (request) {
    case USBDEVFS_GET_CAPABILITIES: {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(umockdev_ioctl_client_get_arg(client), 0, sizeof(guint32), nullptr);
      // As a kernel with a scatter-gather host controller (xHCI): libusb then sends each
      // transfer as one URB.
      const guint32 caps = USBDEVFS_CAP_BULK_SCATTER_GATHER | USBDEVFS_CAP_BULK_CONTINUATION |
                           USBDEVFS_CAP_NO_PACKET_SIZE_LIM | USBDEVFS_CAP_ZERO_PACKET |
                           USBDEVFS_CAP_REAP_AFTER_DISCONNECT;
      std::memcpy(d->data, &caps, sizeof caps);
      umockdev_ioctl_client_complete(client, 0, 0);
      g_object_unref(d);
      return TRUE;
    }
    case USBDEVFS_CLAIMINTERFACE:
    case USBDEVFS_RELEASEINTERFACE:
    case USBDEVFS_SETINTERFACE:
    case USBDEVFS_SETCONFIGURATION:
    case USBDEVFS_CLEAR_HALT:
    case USBDEVFS_RESET:
    case USBDEVFS_RESETEP:
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    case USBDEVFS_GETDRIVER:
    case USBDEVFS_IOCTL:
      umockdev_ioctl_client_complete(client, -1, ENODATA);  // no kernel driver bound
      return TRUE;
    case USBDEVFS_SUBMITURB:
      submit_urb(client);
      return TRUE;
    case USBDEVFS_REAPURB:
    case USBDEVFS_REAPURBNDELAY:
      reap_urb(client);
      return TRUE;
    case USBDEVFS_DISCARDURB:
      discard_urb(client);
      return TRUE;
    default:
      umockdev_ioctl_client_complete(client, -1, ENOTTY);
      return TRUE;
  }
}

void EmulatedCard::submit_urb(UMockdevIoctlClient* client) {
  UMockdevIoctlData* urb_data =
      umockdev_ioctl_data_resolve(umockdev_ioctl_client_get_arg(client), 0, sizeof(usbdevfs_urb), nullptr);
  auto* urb = reinterpret_cast<usbdevfs_urb*>(urb_data->data);
  UMockdevIoctlData* buffer = umockdev_ioctl_data_resolve(urb_data, offsetof(usbdevfs_urb, buffer),
                                                         static_cast<gsize>(urb->buffer_length), nullptr);
  std::lock_guard lock(mutex_);
  const auto* setup = static_cast<const std::uint8_t*>(urb->buffer);
  if (urb->type == USBDEVFS_URB_TYPE_CONTROL && urb->buffer_length >= static_cast<int>(kSetupBytes) &&
      (setup[0] & 0x60U) == 0x40U && std::find(ignored_.begin(), ignored_.end(), setup[1]) != ignored_.end()) {
    control_held_.push_back(urb_data);  // a vendor request the firmware never answers
    umockdev_ioctl_client_complete(client, 0, 0);
  } else if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
    int actual = 0;
    const bool ok = answer_control(static_cast<std::uint8_t*>(urb->buffer), urb->buffer_length, actual);
    urb->actual_length = ok ? actual : 0;
    urb->status = ok ? 0 : -EPIPE;
    completed_.emplace_back(urb_data, urb->status);
    umockdev_ioctl_client_complete(client, 0, 0);
  } else if (urb->type == USBDEVFS_URB_TYPE_BULK && urb->endpoint == usb::kBulkInEndpoint) {
    bulk_in_flight_.push_back({urb_data, false});
    umockdev_ioctl_client_complete(client, 0, 0);
  } else {
    g_object_unref(urb_data);
    umockdev_ioctl_client_complete(client, -1, EINVAL);
  }
  g_object_unref(buffer);
  update_poll_locked();
  changed_.notify_all();
}

void EmulatedCard::reap_urb(UMockdevIoctlClient* client) {
  std::lock_guard lock(mutex_);
  UMockdevIoctlData* done = nullptr;
  if (!completed_.empty()) {
    done = completed_.front().first;
    reinterpret_cast<usbdevfs_urb*>(done->data)->status = completed_.front().second;
    completed_.pop_front();
  } else if (!bulk_in_flight_.empty() && unplugged_) {
    done = bulk_in_flight_.front().data;
    bulk_in_flight_.pop_front();
    auto* urb = reinterpret_cast<usbdevfs_urb*>(done->data);
    urb->actual_length = 0;
    urb->status = -ESHUTDOWN;
  } else if (!bulk_in_flight_.empty() && stall_bulk_ > 0) {
    --stall_bulk_;
    done = bulk_in_flight_.front().data;
    bulk_in_flight_.pop_front();
    auto* urb = reinterpret_cast<usbdevfs_urb*>(done->data);
    urb->actual_length = 0;
    urb->status = -EPIPE;
  } else if (!bulk_in_flight_.empty() && !ready_packets_.empty()) {
    done = bulk_in_flight_.front().data;
    bulk_in_flight_.pop_front();
    auto* urb = reinterpret_cast<usbdevfs_urb*>(done->data);
    ReadyPacket& packet = ready_packets_.front();
    if (static_cast<int>(packet.bytes.size()) > urb->buffer_length) {
      urb->actual_length = 0;
      urb->status = -EOVERFLOW;
      events_lost_ += packet.events.size();
    } else {
      std::memcpy(urb->buffer, packet.bytes.data(), packet.bytes.size());
      urb->actual_length = static_cast<int>(packet.bytes.size());
      urb->status = 0;
      ++packets_sent_;
      for (const CrossingEvent& e : packet.events) {
        digest_.add(e);
        if (options_.keep_events) sent_.push_back(e);
      }
    }
    ready_packets_.pop_front();
  }
  if (done == nullptr) {
    umockdev_ioctl_client_complete(client, -1, EAGAIN);
    update_poll_locked();
    return;
  }
  UMockdevIoctlData* ptr = umockdev_ioctl_data_resolve(umockdev_ioctl_client_get_arg(client), 0, sizeof(gpointer), nullptr);
  umockdev_ioctl_data_set_ptr(ptr, 0, done);
  umockdev_ioctl_client_complete(client, 0, 0);
  g_object_unref(ptr);
  g_object_unref(done);
  update_poll_locked();
  changed_.notify_all();  // room in the FIFO
}

void EmulatedCard::discard_urb(UMockdevIoctlClient* client) {
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  gulong target = 0;
  std::memcpy(&target, arg->data, sizeof target);
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(bulk_in_flight_.begin(), bulk_in_flight_.end(),
                               [&](const Urb& u) { return u.data->client_addr == target; });
  if (it == bulk_in_flight_.end()) {
    const auto held = std::find_if(control_held_.begin(), control_held_.end(),
                                   [&](const UMockdevIoctlData* d) { return d->client_addr == target; });
    if (held == control_held_.end()) {
      umockdev_ioctl_client_complete(client, -1, EINVAL);
      return;
    }
    completed_.emplace_back(*held, -ENOENT);
    control_held_.erase(held);
    umockdev_ioctl_client_complete(client, 0, 0);
    update_poll_locked();
    return;
  }
  completed_.emplace_back(it->data, -ENOENT);
  bulk_in_flight_.erase(it);
  umockdev_ioctl_client_complete(client, 0, 0);
  update_poll_locked();
}

bool EmulatedCard::answer_control(std::uint8_t* b, int buffer_length, int& actual) {
  if (buffer_length < static_cast<int>(kSetupBytes)) return false;
  const std::uint8_t type = b[0];
  const std::uint8_t request = b[1];
  const auto value = static_cast<std::uint16_t>(usb::get_le(b + 2, 2));
  const auto length = static_cast<std::uint16_t>(usb::get_le(b + 6, 2));
  std::uint8_t* data = b + kSetupBytes;
  const auto reply = [&](std::span<const std::uint8_t> r) {
    const std::size_t n = std::min<std::size_t>({r.size(), length, static_cast<std::size_t>(buffer_length) - kSetupBytes});
    std::memcpy(data, r.data(), n);
    actual = static_cast<int>(n);
    return true;
  };
  if (type == kStdDeviceIn && request == kGetDescriptor) {
    const auto kind = static_cast<std::uint8_t>(value >> 8U);
    const auto index = static_cast<std::uint8_t>(value & 0xFFU);
    if (kind == kDeviceDescriptor) return reply(device_descriptor(options_.vendor_id, options_.product_id));
    if (kind != kStringDescriptor) return false;
    if (index == 0) {
      const std::uint8_t langs[] = {4, kStringDescriptor, kLangEnglishUs & 0xFF, kLangEnglishUs >> 8};
      return reply(langs);
    }
    static const char* const strings[] = {"", "rlgc", "RLG counter card (emulated)"};
    return reply(string_descriptor(index == 3 ? options_.serial : index < 3 ? strings[index] : ""));
  }
  if (std::find(refused_.begin(), refused_.end(), request) != refused_.end()) return false;
  if (type == usb::kRequestTypeIn) {
    switch (static_cast<usb::Request>(request)) {
      case usb::Request::get_identity: return reply(usb::encode_identity(options_.identity));
      case usb::Request::get_status: {
        usb::CardStatus s;
        s.flags = streaming_ ? usb::status_running : 0U;
        s.fifo_fill_records = static_cast<std::uint32_t>(ready_packets_.size());
        s.tick_now = last_sent_tick_;
        return reply(usb::encode_status(s));
      }
      default: return false;
    }
  }
  if (type == usb::kRequestTypeOut) {
    actual = length;
    switch (static_cast<usb::Request>(request)) {
      case usb::Request::set_config:
        try {
          config_ = usb::decode_config(std::span<const std::uint8_t>(data, length));
        } catch (const std::runtime_error&) {
          return false;
        }
        return true;
      case usb::Request::start:
        ++starts_;
        streaming_ = true;
        stop_pending_ = false;
        sequence_ = 0;
        start_tick_ = ~Tick{0};  // the firmware takes the gyro's time at its next window
        last_sent_tick_ = 0;
        changed_.notify_all();
        return true;
      case usb::Request::stop:
        ++stops_;
        if (streaming_) stop_pending_ = true;
        changed_.notify_all();
        return true;
      default: return false;
    }
  }
  return false;
}

// ---- firmware -----------------------------------------------------------------------------

void EmulatedCard::queue_packet_locked(std::uint16_t flags, std::span<const CrossingEvent> events, Tick close_tick) {
  if (options_.paced && ready_packets_.size() >= options_.fifo_packets) {
    events_lost_ += events.size();  // FIFO full: the host is not reading
    overflow_flag_next_ = true;
    return;
  }
  if (overflow_flag_next_) flags |= usb::packet_overflow;
  overflow_flag_next_ = false;
  const std::uint32_t sequence = sequence_++;
  last_sent_tick_ = close_tick;
  if (drop_packets_ > 0) {
    --drop_packets_;
    events_lost_ += events.size();
    return;
  }
  ReadyPacket packet;
  usb::PacketWriter::append(packet.bytes, sequence, flags, events, close_tick);
  packet.events.assign(events.begin(), events.end());
  ready_packets_.push_back(std::move(packet));
}

void EmulatedCard::queue_window_locked(std::vector<CrossingEvent>& events, Tick close_tick) {
  if (silent_) return;
  if (overflow_window_) {
    overflow_window_ = false;
    overflow_flag_next_ = true;
    events_lost_ += events.size();
    events.clear();
  }
  const auto heartbeat_ticks = static_cast<Tick>(options_.heartbeat_s * options_.sim.clock_hz);
  if (events.empty()) {
    if (close_tick - last_sent_tick_ >= heartbeat_ticks || overflow_flag_next_) {
      queue_packet_locked(usb::packet_heartbeat, {}, close_tick);
    }
    return;
  }
  const std::size_t per_packet = options_.identity.max_records_per_packet - 1;  // + time marker
  for (std::size_t at = 0; at < events.size(); at += per_packet) {
    const std::size_t n = std::min(per_packet, events.size() - at);
    const bool last = at + n == events.size();
    queue_packet_locked(0, std::span<const CrossingEvent>(events.data() + at, n),
                        last ? close_tick : events[at + n - 1].tick);
  }
}

void EmulatedCard::firmware() {
  sim::VirtualCard gyro(options_.sim);  // the physical gyro: it turns whether or not the host reads
  const auto window_ticks = static_cast<Tick>(options_.sim.block_s * options_.sim.clock_hz);
  EventBlock block;
  std::vector<CrossingEvent> window;
  Tick gyro_now = 0;
  Clock::time_point wall_at_start;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] {
        return quit_ || stop_pending_ ||
               (streaming_ && !unplugged_ && (options_.paced || ready_packets_.size() < options_.fifo_packets));
      });
      if (quit_) return;
      if (stop_pending_) {
        stop_pending_ = false;
        streaming_ = false;
        if (!unplugged_) queue_packet_locked(usb::packet_last, {}, last_sent_tick_);
        update_poll_locked();
        changed_.notify_all();
        continue;
      }
      if (start_tick_ == ~Tick{0}) {
        start_tick_ = gyro_now;
        wall_at_start = Clock::now();
      }
    }
    if (gyro.read(block)) {
      gyro_now = block.complete_until_tick;
    } else {
      block.clear();
      gyro_now += window_ticks;  // the simulation ended: the gyro sits idle, the card ticks on
    }
    window.clear();
    std::unique_lock lock(mutex_);
    const Tick start = start_tick_;
    for (const CrossingEvent& e : block.events) {
      if (e.tick >= start) window.push_back({e.tick - start, e.channel, e.edge});
    }
    const Tick close = gyro_now - start;
    if (options_.paced) {
      lock.unlock();
      std::this_thread::sleep_until(wall_at_start + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(static_cast<double>(close) /
                                                                                      options_.sim.clock_hz)));
      lock.lock();
    }
    if (!streaming_ || unplugged_ || start_tick_ != start) continue;
    queue_window_locked(window, close);
    update_poll_locked();
    changed_.notify_all();
  }
}

}  // namespace rlgc::test
