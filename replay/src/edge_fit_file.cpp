// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/edge_fit_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>
#include <xxhash.h>
#include <zstd.h>

#include "little_endian.hpp"
#include "rlgc/core/compensator/dither_stripper.hpp"

namespace rlgc::rec {
namespace {

constexpr std::array<char, 8> kMagic = {'R', 'L', 'G', 'C', 'E', 'F', 'I', 'T'};
constexpr std::uint32_t kVersion = 1;
// magic, version u32, gyro u32, source fingerprint u64, algorithm id u64, 16 bytes reserved.
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8 + 16;
constexpr long kFingerprintOffset = 16;
// crossings u64; last ψ, turn before, turn after, ω f64; outcome u8, runs u8, flags u8 (bit 0:
// the prediction held), u8 reserved,
// points i32; centre, c₀ f64; run turns i16 × kMaxRuns, u32 reserved; run weights f64 × kMaxRuns.
constexpr std::size_t kRuns = EdgeFit::kMaxRuns;
constexpr std::size_t kRecordBytes = 8 + 4 * 8 + 8 + 2 * 8 + 2 * kRuns + 4 + 8 * kRuns;
// A block: record count u32, stored bytes u32, XXH3 of the stored bytes u64, then zstd.
constexpr std::size_t kBlockHeaderBytes = 4 + 4 + 8;
constexpr std::size_t kBlockRecords = 4096;
// The fastest level: the cache is rewritten on every replay that fits afresh.
constexpr int kZstdLevel = 1;
constexpr std::size_t kFingerprintSpan = std::size_t{64} << 10;

void encode(const EdgeFit& f, std::uint8_t* p) {
  le::put(f.crossings, p);
  le::put_f64(f.last_psi_rad, p + 8);
  le::put_f64(f.turn_before_s, p + 16);
  le::put_f64(f.turn_after_s, p + 24);
  le::put_f64(f.omega_rad_per_s, p + 32);
  p[40] = static_cast<std::uint8_t>(f.outcome);
  p[41] = f.runs;
  p[42] = f.prediction_held ? std::uint8_t{1} : std::uint8_t{0};
  p[43] = 0;
  le::put(static_cast<std::uint32_t>(f.points), p + 44);
  le::put_f64(f.centre_s, p + 48);
  le::put_f64(f.c0_psi_rad, p + 56);
  std::uint8_t* q = p + 64;
  for (std::size_t r = 0; r < kRuns; ++r) le::put(static_cast<std::uint16_t>(f.run_turn[r]), q + 2 * r);
  q += 2 * kRuns;
  le::put(std::uint32_t{0}, q);
  q += 4;
  for (std::size_t r = 0; r < kRuns; ++r) le::put_f64(f.run_weight[r], q + 8 * r);
}

bool decode(const std::uint8_t* p, EdgeFit& f) {
  f.crossings = le::get<std::uint64_t>(p);
  f.last_psi_rad = le::get_f64(p + 8);
  f.turn_before_s = le::get_f64(p + 16);
  f.turn_after_s = le::get_f64(p + 24);
  f.omega_rad_per_s = le::get_f64(p + 32);
  if (p[40] > static_cast<std::uint8_t>(EdgeFit::Outcome::refit) || p[41] > kRuns || p[42] > 1) return false;
  f.outcome = static_cast<EdgeFit::Outcome>(p[40]);
  f.runs = p[41];
  f.prediction_held = p[42] == 1;
  if (f.outcome == EdgeFit::Outcome::sample && f.runs == 0) return false;
  f.points = static_cast<std::int32_t>(le::get<std::uint32_t>(p + 44));
  f.centre_s = le::get_f64(p + 48);
  f.c0_psi_rad = le::get_f64(p + 56);
  const std::uint8_t* q = p + 64;
  for (std::size_t r = 0; r < kRuns; ++r) f.run_turn[r] = static_cast<std::int16_t>(le::get<std::uint16_t>(q + 2 * r));
  q += 2 * kRuns + 4;
  for (std::size_t r = 0; r < kRuns; ++r) f.run_weight[r] = le::get_f64(q + 8 * r);
  return true;
}

std::array<std::uint8_t, kHeaderBytes> encode_header(const EdgeFitHeader& h) {
  std::array<std::uint8_t, kHeaderBytes> b{};
  std::memcpy(b.data(), kMagic.data(), kMagic.size());
  le::put(kVersion, b.data() + 8);
  le::put(h.gyro, b.data() + 12);
  le::put(h.source_fingerprint, b.data() + kFingerprintOffset);
  le::put(h.algorithm_id, b.data() + 24);
  return b;
}

/// Hashes every fit's record (the synthetic train of edge_fit_algorithm_id).
struct HashingLog final : EdgeFitLog {
  XXH3_state_t* state = XXH3_createState();
  std::uint64_t fits = 0;
  HashingLog() { XXH3_64bits_reset(state); }
  ~HashingLog() override { XXH3_freeState(state); }
  HashingLog(const HashingLog&) = delete;
  HashingLog& operator=(const HashingLog&) = delete;
  void on_fit(const EdgeFit& f) override {
    std::array<std::uint8_t, kRecordBytes> b{};
    encode(f, b.data());
    XXH3_64bits_update(state, b.data(), b.size());
    ++fits;
  }
};

}  // namespace

std::optional<std::uint64_t> source_fingerprint(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) return std::nullopt;
  const auto mtime = std::filesystem::last_write_time(file, ec);
  if (ec) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  const std::uint64_t size64 = size;
  const std::int64_t ticks = mtime.time_since_epoch().count();
  XXH3_64bits_update(state, &size64, sizeof size64);
  XXH3_64bits_update(state, &ticks, sizeof ticks);
  std::vector<char> buf(kFingerprintSpan);
  const auto hash_span = [&](std::uint64_t from) {
    in.seekg(static_cast<std::streamoff>(from));
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    XXH3_64bits_update(state, buf.data(), static_cast<std::size_t>(in.gcount()));
    in.clear();
  };
  hash_span(0);
  if (size > kFingerprintSpan) hash_span(size - kFingerprintSpan);
  const std::uint64_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return h;
}

std::uint64_t edge_fit_algorithm_id() {
  static const std::uint64_t id = [] {
    // Six half cycles of a 400-Hz dither of 371 rad of beat phase (a 28-cm gyro's 100 deg/s)
    // on a slow input, stamped at 100 ns, with a step of phase at each turnaround: every pass
    // of the fit runs, and every bit of its outcome goes into the hash.
    constexpr double kFreq_hz = 400.0;
    constexpr double kAmplitude_rad = 371.0;
    constexpr double kInput_rad_per_s = 2000.0;
    constexpr double kStamp_s = 100e-9;
    constexpr double kPhase0_rad = 0.3;
    constexpr int kHalfCycles = 6;
    constexpr double kQuarterTurn_rad = std::numbers::pi / 2.0;
    const double omega = 2.0 * std::numbers::pi * kFreq_hz;
    DitherStripper stripper(0);
    HashingLog log;
    stripper.use_fits(nullptr, &log);
    const auto psi = [&](double t) { return kAmplitude_rad * std::sin(omega * t + kPhase0_rad) + kInput_rad_per_s * t; };
    const double end_s = kHalfCycles * 0.5 / kFreq_hz;
    // Turnarounds where the dither's rate changes sign: ωt + φ₀ = π/2 + kπ.
    int next_turn = 0;
    const auto turn_time = [&](int k) { return (std::numbers::pi / 2.0 + k * std::numbers::pi - kPhase0_rad) / omega; };
    auto level = static_cast<long>(std::floor(psi(0.0) / kQuarterTurn_rad));
    const auto steps = static_cast<long>(end_s / kStamp_s);
    for (long i = 1; i <= steps; ++i) {
      const double t = static_cast<double>(i) * kStamp_s;
      while (turn_time(next_turn) < t) {
        stripper.on_turnaround(turn_time(next_turn), 0.01 * (next_turn + 1), kFreq_hz);
        ++next_turn;
      }
      const auto now = static_cast<long>(std::floor(psi(t) / kQuarterTurn_rad));
      while (level != now) {
        level += now > level ? 1 : -1;
        stripper.on_crossing(t, static_cast<double>(level) * kQuarterTurn_rad);
      }
    }
    std::uint64_t h = XXH3_64bits_digest(log.state);
    // A train that fitted nothing would say nothing about the fit.
    if (log.fits == 0 || stripper.windows_fitted() == 0) h = 0;
    return h;
  }();
  return id;
}

std::filesystem::path edge_fit_path(const std::filesystem::path& file, std::size_t gyro) {
  std::filesystem::path dir = file;
  dir += ".edge-fits";
  return dir / fmt::format("gyro-{}.efit", gyro);
}

std::unique_ptr<EdgeFitReader> EdgeFitReader::open(const std::filesystem::path& path, const EdgeFitHeader& expected,
                                                   std::string& why) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    why = "none yet";
    return nullptr;
  }
  std::array<std::uint8_t, kHeaderBytes> got{};
  const auto want = encode_header(expected);
  if (std::fread(got.data(), 1, got.size(), f) != got.size() || std::memcmp(got.data(), want.data(), 12) != 0 ||
      std::memcmp(got.data() + 12, want.data() + 12, 4) != 0) {
    why = "not an edge-fit cache of this version";
  } else if (std::memcmp(got.data() + 16, want.data() + 16, 8) != 0) {
    why = "made from another version of the file";
  } else if (std::memcmp(got.data() + 24, want.data() + 24, 8) != 0) {
    why = "made by another version of the fit";
  } else {
    return std::unique_ptr<EdgeFitReader>(new EdgeFitReader(f));
  }
  std::fclose(f);
  return nullptr;
}

EdgeFitReader::~EdgeFitReader() { std::fclose(file_); }

bool EdgeFitReader::load_block() {
  block_.clear();
  next_ = 0;
  std::array<std::uint8_t, kBlockHeaderBytes> h{};
  const std::size_t got = std::fread(h.data(), 1, h.size(), file_);
  if (got == 0 && std::feof(file_)) return false;  // the end
  const auto count = le::get<std::uint32_t>(h.data());
  const auto stored_bytes = le::get<std::uint32_t>(h.data() + 4);
  const auto hash = le::get<std::uint64_t>(h.data() + 8);
  if (got != h.size() || count == 0 || count > kBlockRecords ||
      stored_bytes > ZSTD_compressBound(kBlockRecords * kRecordBytes)) {
    problem_ = fmt::format("a bad block header after {} records", read_);
    return false;
  }
  std::vector<std::uint8_t> stored(stored_bytes);
  if (std::fread(stored.data(), 1, stored.size(), file_) != stored.size() ||
      XXH3_64bits(stored.data(), stored.size()) != hash) {
    problem_ = fmt::format("a block that does not check after {} records", read_);
    return false;
  }
  std::vector<std::uint8_t> raw(count * kRecordBytes);
  const std::size_t n = ZSTD_decompress(raw.data(), raw.size(), stored.data(), stored.size());
  if (ZSTD_isError(n) != 0U || n != raw.size()) {
    problem_ = fmt::format("a block that does not decompress after {} records", read_);
    return false;
  }
  block_.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (!decode(raw.data() + i * kRecordBytes, block_[i])) {
      problem_ = fmt::format("a malformed record after {} records", read_ + i);
      block_.resize(i);
      break;
    }
  }
  return !block_.empty();
}

const EdgeFit* EdgeFitReader::peek() {
  if (next_ == block_.size()) {
    if (ended_ || !problem_.empty() || !load_block()) {
      ended_ = true;
      return nullptr;
    }
  }
  return &block_[next_];
}

void EdgeFitReader::pop() {
  if (peek() == nullptr) return;
  ++next_;
  ++read_;
}

namespace {
/// Removes what writers of `path` that are no longer running left (a crash, a kill): their
/// `.partial-PID` files are never read, and would only fill the directory.
void remove_stale_partials(const std::filesystem::path& path) {
  const std::string prefix = path.filename().string() + ".partial-";
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(path.parent_path(), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const auto pid = static_cast<pid_t>(std::stol(digits));
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // still running (or not ours to judge)
    std::filesystem::remove(entry.path(), ec);
  }
}
}  // namespace

EdgeFitWriter::EdgeFitWriter(std::filesystem::path path, const EdgeFitHeader& header) : path_(std::move(path)) {
  std::error_code ec;
  // A directory whose mode grants no one write access is someone's read-only data (a shared
  // set of recordings): root, whom the kernel lets write there anyway, leaves it as it is.
  const std::filesystem::path dir = path_.parent_path();
  const std::filesystem::path nearest = std::filesystem::exists(dir, ec) ? dir : dir.parent_path();
  const std::filesystem::perms mode = std::filesystem::status(nearest.empty() ? "." : nearest, ec).permissions();
  using std::filesystem::perms;
  if (!ec && (mode & (perms::owner_write | perms::group_write | perms::others_write)) == perms::none) {
    throw std::runtime_error(fmt::format("{} is read-only", nearest.string()));
  }
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create {}: {}", path_.parent_path().string(), ec.message()));
  remove_stale_partials(path_);
  partial_ = path_;
  partial_ += fmt::format(".partial-{}", ::getpid());
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error(fmt::format("cannot write {}: {}", partial_.string(), std::strerror(errno)));
  const auto h = encode_header(header);
  failed_ = std::fwrite(h.data(), 1, h.size(), file_) != h.size();
  block_.reserve(kBlockRecords);
}

EdgeFitWriter::~EdgeFitWriter() { abandon(); }

void EdgeFitWriter::on_fit(const EdgeFit& fit) {
  if (file_ == nullptr || failed_) return;
  block_.push_back(fit);
  ++records_;
  if (block_.size() == kBlockRecords) write_block();
}

void EdgeFitWriter::write_block() {
  if (block_.empty() || failed_) return;
  std::vector<std::uint8_t> raw(block_.size() * kRecordBytes);
  for (std::size_t i = 0; i < block_.size(); ++i) encode(block_[i], raw.data() + i * kRecordBytes);
  std::vector<std::uint8_t> stored(ZSTD_compressBound(raw.size()));
  const std::size_t n = ZSTD_compress(stored.data(), stored.size(), raw.data(), raw.size(), kZstdLevel);
  if (ZSTD_isError(n) != 0U) {
    failed_ = true;
    return;
  }
  std::array<std::uint8_t, kBlockHeaderBytes> h{};
  le::put(static_cast<std::uint32_t>(block_.size()), h.data());
  le::put(static_cast<std::uint32_t>(n), h.data() + 4);
  le::put(XXH3_64bits(stored.data(), n), h.data() + 8);
  failed_ = std::fwrite(h.data(), 1, h.size(), file_) != h.size() || std::fwrite(stored.data(), 1, n, file_) != n;
  block_.clear();
}

void EdgeFitWriter::commit(std::optional<std::uint64_t> source_fingerprint) {
  if (file_ == nullptr) return;
  write_block();
  if (source_fingerprint && !failed_) {
    std::array<std::uint8_t, 8> b{};
    le::put(*source_fingerprint, b.data());
    failed_ = std::fseek(file_, kFingerprintOffset, SEEK_SET) != 0 || std::fwrite(b.data(), 1, b.size(), file_) != b.size();
  }
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (failed_ || !closed) {
    abandon();
    throw std::runtime_error(fmt::format("writing {} failed", partial_.string()));
  }
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) {
    abandon();
    throw std::runtime_error(fmt::format("cannot put {} in place: {}", path_.string(), ec.message()));
  }
}

void EdgeFitWriter::abandon() {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  std::error_code ec;
  std::filesystem::remove(partial_, ec);
}

}  // namespace rlgc::rec
