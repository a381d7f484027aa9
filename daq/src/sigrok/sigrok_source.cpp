// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/sigrok/sigrok_source.hpp"

#include <libsigrokcxx/libsigrokcxx.hpp>

namespace sr = ::sigrok;  // libsigrok's C++ bindings; rlgc::sigrok is ours

#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "rlgc/daq/sigrok/logic_edges.hpp"
#include "rlgc/daq/sigrok/logic_map.hpp"

namespace rlgc::sigrok {
namespace {

/// A block goes to the session after this many edges or samples, whichever comes first:
/// small enough for a live view, large enough that the per-block cost vanishes.
constexpr std::size_t kBlockEvents = 1 << 16;
constexpr std::uint64_t kBlockSamples = 1 << 22;

/// libsigrok's messages at error level, kept for the sentence an error becomes (libsigrok's
/// own exceptions say only "generic/unspecified error").
std::mutex g_log_mutex;
std::string g_last_log;

std::shared_ptr<sr::Context> make_context() {
  std::shared_ptr<sr::Context> ctx = sr::Context::create();
  ctx->set_log_level(sr::LogLevel::ERR);
  ctx->set_log_callback([](const sr::LogLevel*, std::string message) {
    const std::lock_guard lock(g_log_mutex);
    while (!message.empty() && (message.back() == '\n' || message.back() == '.')) message.pop_back();
    g_last_log = std::move(message);
  });
  return ctx;
}

std::string take_log() {
  const std::lock_guard lock(g_log_mutex);
  std::string s = std::move(g_last_log);
  g_last_log.clear();
  return s;
}

std::string why(const sr::Error& e) {
  const std::string log = take_log();
  return log.empty() ? std::string(e.what()) : fmt::format("{} ({})", e.what(), log);
}

}  // namespace

SigrokLiveOptions parse_sigrok_device(const std::string& text) {
  SigrokLiveOptions o;
  std::size_t pos = text.find(':');
  o.driver = text.substr(0, pos);
  if (o.driver.empty()) throw SigrokError("sigrok: a driver is needed, e.g. --source sigrok:fx2lafw or sigrok:demo");
  while (pos != std::string::npos) {
    const std::size_t next = text.find(':', pos + 1);
    const std::string item = text.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    pos = next;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw SigrokError(fmt::format("sigrok:{}: setting '{}' must be KEY=VALUE (e.g. conn=1.5, pattern=graycode)", o.driver, item));
    }
    o.settings.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return o;
}

struct SigrokSource::Impl {
  SigrokSourceOptions options;
  SourceInfo info;
  SrMetadata metadata;
  std::string map_text;
  std::string description;
  std::vector<unsigned> bits;
  double samplerate_hz = 0.0;
  bool live = false;
  std::uint64_t file_samples = 0;     // what the zip holds
  std::string missing_chunk;
  std::uint64_t sample_limit = 0;     // live: what the device was asked for (0: none)

  std::shared_ptr<sr::Context> ctx;
  std::shared_ptr<sr::Session> session;
  std::shared_ptr<sr::HardwareDevice> device;
  std::thread worker;

  // Shared between the libsigrok thread and the reader.
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::deque<EventBlock> queue;
  bool finished = false;
  bool stop_requested = false;
  std::exception_ptr error;
  std::uint64_t delivered = 0;
  std::uint64_t lost = 0;
  std::vector<std::string> notes;

  // The libsigrok thread's own.
  std::optional<LogicEdgeExtractor> extractor;
  EventBlock building;
  std::uint64_t block_start = 0;
  std::optional<StreamGap> pending_gap;

  void on_packet(const std::shared_ptr<sr::Packet>& packet);
  void push(bool last);
  void run();
};

void SigrokSource::Impl::on_packet(const std::shared_ptr<sr::Packet>& packet) {
  if (packet->type() != sr::PacketType::LOGIC) return;
  const auto logic = std::dynamic_pointer_cast<sr::Logic>(packet->payload());
  if (!logic) return;
  const unsigned unit = logic->unit_size();
  if (!extractor) {
    if (!live && unit != metadata.unitsize) {
      throw SigrokError(fmt::format("{}: libsigrok delivers {}-byte samples but the metadata says unitsize {}",
                                    options.file, unit, metadata.unitsize));
    }
    try {
      extractor.emplace(bits, unit);
    } catch (const std::invalid_argument& e) {
      throw SigrokError(fmt::format("{}: {}", description, e.what()));
    }
  } else if (unit != extractor->unit_size()) {
    throw SigrokError(fmt::format("{}: the sample width changed from {} to {} bytes mid-capture", description,
                                  extractor->unit_size(), unit));
  }
  const auto* data = static_cast<const std::uint8_t*>(logic->data_pointer());
  extractor->feed(std::span<const std::uint8_t>(data, logic->data_length()), building.events);
  building.complete_until_tick = extractor->samples();
  if (building.events.size() >= kBlockEvents || extractor->samples() - block_start >= kBlockSamples) push(false);
}

void SigrokSource::Impl::push(bool last) {
  std::unique_lock lock(mutex);
  delivered = extractor ? extractor->samples() : 0;
  if (!live) {
    // A file waits for the session: nothing is ever lost.
    changed.wait(lock, [&] { return queue.size() < options.max_queued_blocks || stop_requested; });
  } else if (queue.size() >= options.max_queued_blocks && !last) {
    // A live device cannot wait: this block is lost, and says so as a gap.
    const StreamGap g{block_start, building.complete_until_tick};
    lost += g.to_tick - g.from_tick;
    pending_gap = pending_gap ? StreamGap{pending_gap->from_tick, g.to_tick} : g;
    building.clear();
    block_start = building.complete_until_tick;
    return;
  }
  if (pending_gap) {
    building.gaps.insert(building.gaps.begin(), *pending_gap);
    pending_gap.reset();
  }
  queue.push_back(std::move(building));
  building = EventBlock{};
  building.complete_until_tick = delivered;
  block_start = delivered;
  lock.unlock();
  changed.notify_all();
}

void SigrokSource::Impl::run() {
  std::exception_ptr failure;
  try {
    session->add_datafeed_callback([this](std::shared_ptr<sr::Device>, std::shared_ptr<sr::Packet> p) {
      try {
        on_packet(p);
      } catch (...) {
        {
          const std::lock_guard lock(mutex);
          if (!error) error = std::current_exception();
        }
        session->stop();
      }
    });
    session->start();
    session->run();
  } catch (const sr::Error& e) {
    failure = std::make_exception_ptr(SigrokError(fmt::format("{}: {}", description, why(e))));
  } catch (...) {
    failure = std::current_exception();
  }
  bool stopped_by_us = false;
  {
    const std::lock_guard lock(mutex);
    stopped_by_us = stop_requested;
    if (!error) error = failure;
  }
  const std::uint64_t got = extractor ? extractor->samples() : 0;
  if (!live && !error && !stopped_by_us && got < file_samples) {
    // libsigrok stopped short of what the zip holds: a damaged or missing chunk.
    building.gaps.push_back(StreamGap{got, file_samples});
    building.complete_until_tick = file_samples;
    const std::lock_guard lock(mutex);
    lost += file_samples - got;
    notes.push_back(fmt::format("{}: libsigrok read {} of the {} samples the file holds{}: the rest is a gap",
                                options.file, got, file_samples,
                                missing_chunk.empty() ? "" : fmt::format(" (chunk {} is missing, and libsigrok stops there)", missing_chunk)));
  }
  if (live && !error && !stopped_by_us && sample_limit > 0 && got < sample_limit) {
    const std::lock_guard lock(mutex);
    error = std::make_exception_ptr(SigrokError(fmt::format(
        "{} stopped after {} of the {} samples asked for ({:.3f} s): unplugged, or its firmware stopped{}", description, got,
        sample_limit, static_cast<double>(got) / samplerate_hz, [] { const std::string l = take_log(); return l.empty() ? std::string() : " (" + l + ")"; }())));
  }
  if (extractor || !building.gaps.empty()) push(true);
  {
    const std::lock_guard lock(mutex);
    finished = true;
  }
  changed.notify_all();
}

SigrokSource::SigrokSource(const SigrokSourceOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  std::vector<SrChannel> channels;
  try {
    s.ctx = make_context();
    if (!options.file.empty()) {
      const SrFileContents c = inspect_sr_file(options.file);
      s.metadata = c.metadata;
      s.file_samples = c.samples;
      s.missing_chunk = c.missing_chunk;
      s.file_samples += c.samples_after_missing;
      s.samplerate_hz = c.metadata.samplerate_hz;
      channels = c.metadata.channels;
      s.description = options.file;
      s.session = s.ctx->load_session(options.file);
      s.info.kind = "sigrok";
      s.info.identity = options.file;
    } else {
      s.live = true;
      const SigrokLiveOptions& lo = options.live;
      auto drivers = s.ctx->drivers();
      const auto d = drivers.find(lo.driver);
      if (d == drivers.end()) {
        throw SigrokError(fmt::format("sigrok: no driver '{}' in libsigrok {} (e.g. fx2lafw, demo; sigrok-cli -L lists them)",
                                      lo.driver, sr::Context::lib_version()));
      }
      std::shared_ptr<sr::Driver> driver = d->second;
      std::map<const sr::ConfigKey*, Glib::VariantBase> scan;
      std::vector<std::pair<const sr::ConfigKey*, Glib::VariantBase>> settings;
      const auto scan_keys = driver->scan_options();
      for (const auto& [key, value] : lo.settings) {
        const sr::ConfigKey* k = nullptr;
        try {
          k = sr::ConfigKey::get_by_identifier(key);
        } catch (const std::exception&) {
          throw SigrokError(fmt::format("sigrok:{}: '{}' is not a sigrok setting", lo.driver, key));
        }
        Glib::VariantBase v;
        try {
          v = k->parse_string(value);
        } catch (const std::exception&) {
          throw SigrokError(fmt::format("sigrok:{}: {}={} is not a value for {}", lo.driver, key, value, key));
        }
        if (scan_keys.contains(k)) {
          scan[k] = v;
        } else {
          settings.emplace_back(k, v);
        }
      }
      const auto found = driver->scan(scan);
      if (found.empty()) {
        throw SigrokError(fmt::format("sigrok:{}: no device found (is it plugged in, and may this user open it? "
                                      "udev rules: docs/sigrok.md)",
                                      lo.driver));
      }
      s.device = found.front();
      s.device->open();
      if (lo.samplerate_hz > 0.0) {
        try {
          s.device->config_set(sr::ConfigKey::SAMPLERATE,
                               Glib::Variant<guint64>::create(static_cast<guint64>(std::llround(lo.samplerate_hz))));
        } catch (const sr::Error& e) {
          throw SigrokError(fmt::format("sigrok:{}: samplerate {:g} Hz refused: {}", lo.driver, lo.samplerate_hz, why(e)));
        }
      }
      const auto device_rate_hz = [&] {
        return static_cast<double>(
            Glib::VariantBase::cast_dynamic<Glib::Variant<guint64>>(s.device->config_get(sr::ConfigKey::SAMPLERATE)).get());
      };
      s.samplerate_hz = device_rate_hz();
      if (lo.duration_s > 0.0) {
        s.sample_limit = static_cast<std::uint64_t>(std::ceil(lo.duration_s * s.samplerate_hz));
        s.device->config_set(sr::ConfigKey::LIMIT_SAMPLES, Glib::Variant<guint64>::create(s.sample_limit));
      }
      // The user's settings last: they win over the rate and limit set above (a driver may
      // clear one limit when another is set).
      for (const auto& [k, v] : settings) {
        bool set = false;
        try {
          s.device->config_set(k, v);
          set = true;
        } catch (const sr::Error&) {
          for (const auto& [name, group] : s.device->channel_groups()) {
            try {
              group->config_set(k, v);
              set = true;
            } catch (const sr::Error&) {
            }
          }
        }
        if (!set) throw SigrokError(fmt::format("sigrok:{}: the device does not take {}", lo.driver, k->identifier()));
      }
      // A setting may have changed the rate: the clock is what the device says now.
      const double rate_now = device_rate_hz();
      if (rate_now != s.samplerate_hz && s.sample_limit > 0) {
        s.sample_limit = static_cast<std::uint64_t>(std::ceil(lo.duration_s * rate_now));
      }
      s.samplerate_hz = rate_now;
      for (const auto& ch : s.device->channels()) {
        if (ch->type() == sr::ChannelType::LOGIC) channels.push_back(SrChannel{ch->index(), ch->name()});
      }
      const std::string serial = s.device->serial_number();
      std::string what;
      for (const std::string& part : {s.device->vendor(), s.device->model(), serial}) {
        if (!part.empty()) what += (what.empty() ? "" : " ") + part;
      }
      s.description = fmt::format("sigrok:{} ({})", lo.driver, what.empty() ? "no name" : what);
      s.session = s.ctx->create_session();
      s.session->add_device(s.device);
      s.info.kind = "sigrok";
      s.info.identity = s.device->serial_number().empty() ? "sigrok:" + lo.driver : s.device->serial_number();
    }
  } catch (const sr::Error& e) {
    throw SigrokError(fmt::format("{}: {}", options.file.empty() ? "sigrok:" + options.live.driver : options.file, why(e)));
  }
  const LogicMap map = parse_logic_map(options.map, channels, s.description);
  s.bits = map.bits;
  s.map_text = map.text;
  s.info.clock = CardClock{s.samplerate_hz};
  s.info.channels = map.channels;
  for (std::size_t g = 0; g < map.channels.gyro_count(); ++g) s.info.gyro_serials.push_back(fmt::format("SR-{}", g));
  s.worker = std::thread([this] { impl_->run(); });
}

SigrokSource::~SigrokSource() {
  request_stop();
  {
    std::unique_lock lock(impl_->mutex);
    impl_->queue.clear();
  }
  impl_->changed.notify_all();
  if (impl_->worker.joinable()) {
    // The libsigrok thread may still be waiting for room: keep making room until it ends.
    for (;;) {
      std::unique_lock lock(impl_->mutex);
      if (impl_->changed.wait_for(lock, std::chrono::milliseconds(10), [&] { return impl_->finished; })) break;
      impl_->queue.clear();
      lock.unlock();
      impl_->changed.notify_all();
    }
    impl_->worker.join();
  }
  if (impl_->device) {
    try {
      impl_->device->close();
    } catch (const sr::Error&) {  // already gone: nothing left to release
    }
  }
}

const SourceInfo& SigrokSource::info() const { return impl_->info; }

bool SigrokSource::read(EventBlock& block) {
  Impl& s = *impl_;
  std::unique_lock lock(s.mutex);
  s.changed.wait(lock, [&] { return !s.queue.empty() || s.finished; });
  if (!s.queue.empty()) {
    block = std::move(s.queue.front());
    s.queue.pop_front();
    lock.unlock();
    s.changed.notify_all();
    return true;
  }
  if (s.error) {
    const std::exception_ptr e = s.error;
    s.error = nullptr;
    std::rethrow_exception(e);
  }
  return false;
}

bool SigrokSource::request_stop() {
  Impl& s = *impl_;
  {
    const std::lock_guard lock(s.mutex);
    if (s.stop_requested || s.finished) return true;
    s.stop_requested = true;
  }
  s.changed.notify_all();
  try {
    if (s.session) s.session->stop();
  } catch (const sr::Error&) {  // not running (any more): it ends by itself
  }
  return true;
}

bool SigrokSource::live() const { return impl_->live; }
double SigrokSource::samplerate_hz() const { return impl_->samplerate_hz; }
const std::string& SigrokSource::map_text() const { return impl_->map_text; }
std::string SigrokSource::description() const { return impl_->description; }
const SrMetadata& SigrokSource::metadata() const { return impl_->metadata; }

std::uint64_t SigrokSource::samples() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->delivered;
}

std::uint64_t SigrokSource::lost_samples() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->lost;
}

std::vector<std::string> SigrokSource::notes() const {
  const std::lock_guard lock(impl_->mutex);
  std::vector<std::string> n = impl_->notes;
  if (impl_->live && impl_->lost > 0) {
    n.push_back(fmt::format("{}: {} samples ({:.3f} s) lost because the session could not keep up: marked as gaps",
                            impl_->description, impl_->lost, static_cast<double>(impl_->lost) / impl_->samplerate_hz));
  }
  return n;
}

std::vector<SigrokDeviceListing> list_sigrok_devices() {
  std::vector<SigrokDeviceListing> out;
  // Drivers that find their devices on USB without a connection string; serial-port drivers
  // would probe every port, which a listing must not do.
  static const char* const kUsbDrivers[] = {"fx2lafw", "saleae-logic16", "dreamsourcelab-dslogic", "asix-sigma",
                                            "saleae-logic-pro", "hantek-4032l", "lecroy-logicstudio", "zeroplus-logic-cube"};
  try {
    const std::shared_ptr<sr::Context> ctx = make_context();
    auto drivers = ctx->drivers();
    for (const char* name : kUsbDrivers) {
      const auto d = drivers.find(name);
      if (d == drivers.end()) continue;
      try {
        for (const auto& dev : d->second->scan()) {
          SigrokDeviceListing l;
          l.spec = fmt::format("sigrok:{}", name);
          const std::string serial = dev->serial_number();
          l.description = fmt::format("{} {}{}{}", dev->vendor(), dev->model(), serial.empty() ? "" : " ", serial);
          for (const auto& ch : dev->channels()) {
            if (ch->type() == sr::ChannelType::LOGIC) l.channels.push_back(ch->name());
          }
          out.push_back(std::move(l));
        }
      } catch (const sr::Error&) {  // a driver that cannot scan here (no USB access): nothing found
      }
    }
    SigrokDeviceListing demo;
    demo.spec = "sigrok:demo";
    demo.description = "libsigrok's demo device (test patterns, no hardware)";
    out.push_back(std::move(demo));
  } catch (const sr::Error&) {
  }
  return out;
}

}  // namespace rlgc::sigrok
