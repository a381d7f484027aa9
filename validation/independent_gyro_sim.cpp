// SPDX-License-Identifier: GPL-3.0-or-later
//
// An independent RLG simulator: a second model of the gyro and its readout, written from
// ../shared/methods.md and PicoQuant's PTU format description alone, sharing no code, no
// header and no modelling choice with rlgc's virtual gyro (daq/). rlgc is judged on
// recordings from simulators it has never seen; this is one of them, kept in the tree so that
// the whole pipeline (a time tagger's file, import, replay, compensator, Allan deviation) is
// checked against a truth rlgc did not compute.
//
// Where it differs from the virtual gyro on purpose:
//  - the dither is a self-oscillating resonator (finite Q, a velocity-feedback drive with an
//    amplitude loop) whose drive's gain is noisy, so its amplitude wanders with a rate that is
//    rough within a period, and, where asked, shaken by a white force, so its phase wanders
//    too (the virtual gyro's phase never does); its frequency is the resonator's, not the
//    nominal one;
//  - the lock-in term carries a second harmonic, the rate noise is band-limited white;
//  - everything is integrated by one classical RK4 over the state (θ, θ̇, ψ, ψ₀), crossings are
//    found on the step's cubic Hermite interpolant, stamped by a counter of any resolution;
//  - the output is a MultiHarp-style T2 PTU file (records of 32 bits, 25-bit time tags with
//    overflow records), which rlgc reads as it reads a real tagger's.
//
// Truth, as methods.md §5 defines it: the lock-in error e = ψ − ψ₀ (ψ₀ the lock-in-free twin
// under the same dither and rate noise), sampled at every rising zero of the dither angle (the
// peak of the positive rate, once a cycle); RW = std(per-cycle increment)/(2πK)·√f.
//
// Usage: rlgc-independent-sim key=value ... out=FILE.ptu truth=FILE.json (every key: --help).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kHeNeWavelength_m = 632.8e-9;
constexpr double kEarthRate_rad_per_s = 7.292115e-5;
constexpr double kDeg = kPi / 180.0;
/// rad/√s → deg/√h: ×(180/π) to degrees, ×√3600 = 60 to hours.
constexpr double kRadPerRtSToDegPerRtH = 180.0 / kPi * 60.0;

// ---------------------------------------------------------------------------------------------
// Parameters: every one has a default, every one can be set as key=value.

struct Params {
  double duration_s = 20.0;
  double length_m = 0.22;           // cavity perimeter
  std::string shape = "square";     // square | triangle
  double latitude_deg = 48.1;
  double dither_hz = 512.3;         // the resonator's natural frequency
  double dither_q = 800.0;          // its quality factor
  double dither_rate_deg_s = 120.0; // the amplitude loop's set point, as a peak rate
  double agc_time_s = 0.005;        // the amplitude loop's time constant
  double drive_wander = 0.02;       // the drive's gain noise, as the RMS relative amplitude it leaves
  double drive_bw_hz = 100.0;       // that noise's bandwidth (first order)
  double force_wander = 0.001;      // a white force's level (bench vibration), the same way
  double lockin_deg_s = 0.08;       // Ω_L
  double beta_rad = 1.1;            // β
  double h2 = 0.15;                 // second harmonic of the lock-in term, relative
  double beta2_rad = 0.4;
  double rate_noise_deg_rt_h = 0.0; // white rate noise (the quantum limit)
  double offset_a = 0.02;           // comparator offsets, fraction of the beat's amplitude
  double offset_b = -0.015;
  double quad_error_rad = 0.03;     // B's departure from quadrature
  double resolution_s = 12.5e-9;    // the tagger's time unit (an 80 MHz counter)
  double step_s = 1e-7;             // integrator step
  double noise_step_s = 1e-6;       // the force and the rate noise are held this long
  // dither_model=resonator (above), or a prescribed rate A(t)·sin ωt (ω = 2π·dither) whose
  // amplitude is drawn once a cycle (methods.md's "varied randomly every dither cycle"),
  // cycle_noise RMS relative, a cycle starting cycle_phase degrees into the sine (0: at a
  // turnaround, 90: at the peak rate): "hold" keeps it through the cycle (its rate's slope, or
  // at 90 its rate, jumps where cycles meet), "linear" runs between the cycles' values.
  std::string dither_model = "resonator";
  double cycle_noise = 0.05;
  double cycle_phase_deg = 90.0;
  std::uint64_t seed = 7;
  bool pickoff = true;              // stamp the dither's rising zeros on input 5
  std::string out;
  std::string truth;
  std::string zeros;  // optional: CSV of the lock-in error at every zero of the dither angle
};

void usage() {
  Params d;
  std::cout << "rlgc-independent-sim: an RLG and time tagger written independently of rlgc; a PTU T2 file and its truth\n"
               "usage: rlgc-independent-sim [key=value ...] out=FILE.ptu truth=FILE.json\n"
               "  duration=" << d.duration_s << " s, length=" << d.length_m << " m, shape=" << d.shape
            << ", latitude=" << d.latitude_deg << " deg\n"
               "  dither=" << d.dither_hz << " Hz (the resonator's), q=" << d.dither_q << ", dither_rate=" << d.dither_rate_deg_s
            << " deg/s (peak), agc_time=" << d.agc_time_s << " s\n"
               "  drive_wander=" << d.drive_wander << " (RMS relative amplitude from the drive's gain noise), drive_bw=" << d.drive_bw_hz
            << " Hz, force_wander=" << d.force_wander << " (the same from a white force on the dither)\n"
               "  lockin=" << d.lockin_deg_s << " deg/s, beta=" << d.beta_rad << " rad, h2=" << d.h2 << ", beta2=" << d.beta2_rad
            << " rad, rate_noise=" << d.rate_noise_deg_rt_h << " deg/rt-h\n"
               "  offset_a=" << d.offset_a << ", offset_b=" << d.offset_b << ", quad_error=" << d.quad_error_rad
            << " rad, resolution=" << d.resolution_s << " s, step=" << d.step_s << " s, noise_step=" << d.noise_step_s
            << " s, seed=" << d.seed << ", pickoff=1\n"
               "  dither_model=" << d.dither_model << " (or hold, linear: a prescribed rate A*sin(wt), A drawn each cycle with\n"
               "  cycle_noise=" << d.cycle_noise << " RMS relative, a cycle starting cycle_phase=" << d.cycle_phase_deg
            << " deg into the sine; hold keeps A through a cycle, linear runs\n"
               "  between the cycles' values; q, agc_time, drive_* and force_wander are the resonator's)\n"
               "  zeros=FILE.csv: the lock-in error e = psi - psi0 at every zero of the dither angle (a turnaround's true\n"
               "  step is the change of e across it)\n"
               "inputs: 1 A rising, 2 A falling, 3 B rising, 4 B falling, 5 pick-off (dither angle rising through 0)\n"
               "  rlgc import FILE.ptu --map 1:A+,2:A-,3:B+,4:B-,5:P+ --length L --shape S --dither-freq F ...\n";
}

Params parse(int argc, char** argv) {
  Params p;
  std::map<std::string, std::string> kv;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage();
      std::exit(0);
    }
    const auto eq = a.find('=');
    if (eq == std::string::npos) throw std::runtime_error("expected key=value, got '" + a + "'");
    kv[a.substr(0, eq)] = a.substr(eq + 1);
  }
  auto num = [&](const char* key, double& v) {
    if (auto it = kv.find(key); it != kv.end()) {
      std::size_t used = 0;
      v = std::stod(it->second, &used);
      if (used != it->second.size()) throw std::runtime_error(std::string("bad number for ") + key);
      kv.erase(it);
    }
  };
  num("duration", p.duration_s);
  num("length", p.length_m);
  num("latitude", p.latitude_deg);
  num("dither", p.dither_hz);
  num("q", p.dither_q);
  num("dither_rate", p.dither_rate_deg_s);
  num("agc_time", p.agc_time_s);
  num("drive_wander", p.drive_wander);
  num("drive_bw", p.drive_bw_hz);
  num("force_wander", p.force_wander);
  num("lockin", p.lockin_deg_s);
  num("beta", p.beta_rad);
  num("h2", p.h2);
  num("beta2", p.beta2_rad);
  num("rate_noise", p.rate_noise_deg_rt_h);
  num("offset_a", p.offset_a);
  num("offset_b", p.offset_b);
  num("quad_error", p.quad_error_rad);
  num("resolution", p.resolution_s);
  num("step", p.step_s);
  num("noise_step", p.noise_step_s);
  num("cycle_noise", p.cycle_noise);
  num("cycle_phase", p.cycle_phase_deg);
  double seed = static_cast<double>(p.seed);
  num("seed", seed);
  p.seed = static_cast<std::uint64_t>(seed);
  double pick = 1.0;
  num("pickoff", pick);
  p.pickoff = pick != 0.0;
  auto text = [&](const char* key, std::string& v) {
    if (auto it = kv.find(key); it != kv.end()) {
      v = it->second;
      kv.erase(it);
    }
  };
  text("shape", p.shape);
  text("out", p.out);
  text("truth", p.truth);
  text("zeros", p.zeros);
  text("dither_model", p.dither_model);
  if (!kv.empty()) throw std::runtime_error("unknown key '" + kv.begin()->first + "' (see --help)");
  if (p.out.empty() || p.truth.empty()) throw std::runtime_error("out=FILE.ptu and truth=FILE.json are required");
  if (p.shape != "square" && p.shape != "triangle") throw std::runtime_error("shape must be square or triangle");
  if (p.dither_model != "resonator" && p.dither_model != "hold" && p.dither_model != "linear") {
    throw std::runtime_error("dither_model must be resonator, hold or linear");
  }
  if (!(p.cycle_noise >= 0) || !(p.cycle_noise < 0.5) || !(p.cycle_phase_deg >= 0) || !(p.cycle_phase_deg < 360)) {
    throw std::runtime_error("cycle_noise must lie in [0, 0.5) and cycle_phase in [0, 360)");
  }
  if (!(p.duration_s > 0) || !(p.length_m > 0) || !(p.dither_hz > 0) || !(p.dither_q > 1) ||
      !(p.dither_rate_deg_s > 0) || !(p.agc_time_s > 0) || !(p.drive_wander >= 0) ||
      !(p.drive_bw_hz > 0) || !(p.force_wander >= 0) || !(p.lockin_deg_s >= 0) ||
      !(p.resolution_s > 0) || !(p.step_s > 0) || !(p.noise_step_s >= p.step_s) || std::abs(p.offset_a) >= 1 ||
      std::abs(p.offset_b) >= 1) {
    throw std::runtime_error("a parameter is out of range (see --help)");
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Normal deviates from a 64-bit generator by Box–Muller, so that a seed gives the same file
// with any standard library.

class Normal {
 public:
  explicit Normal(std::uint64_t seed) : gen_(seed) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    double u1 = 0.0;
    do {
      u1 = static_cast<double>(gen_() >> 11) * 0x1.0p-53;
    } while (u1 <= 0.0);
    const double u2 = static_cast<double>(gen_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * kPi * u2);
    have_ = true;
    return r * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool have_ = false;
};

// ---------------------------------------------------------------------------------------------
// The model. State y = (θ, θ̇, ψ, ψ₀): dither angle (rad) and rate, Sagnac phase with and
// without the lock-in (rad).

struct State {
  double th, thd, psi, psi0;
};

struct Model {
  double w0;            // resonator's natural angular frequency
  double damping;       // ω₀/Q
  double amp_set_rad;   // amplitude loop's set point (dither angle amplitude)
  double agc_gain;      // proportional gain of the drive's negative damping
  double two_pi_k;      // 2πK
  double rate_in;       // Ω_in, rad/s
  double lockin;        // Ω_L, rad/s
  double beta, h2, beta2;
  // Held over one noise step:
  double drive_noise = 0.0; // 1/s: the drive's gain, beyond what the amplitude loop asks
  double force = 0.0;       // rad/s²
  double rate_noise = 0.0;  // rad/s

  // A prescribed dither (dither_model hold or linear): cycle k's peak rate at [k + 1], the
  // cycles starting cycle_start of a period into the sine.
  const std::vector<double>* cycle_amp = nullptr;
  bool linear = false;
  double cycle_start = 0.0;

  double prescribed_amplitude(double t) const {
    const double c = t * w0 / (2 * std::numbers::pi) - cycle_start;
    const double k = std::floor(c);
    const auto last = cycle_amp->size() - 2;
    const auto i = static_cast<std::size_t>(std::clamp(k + 1.0, 0.0, static_cast<double>(last)));
    return linear ? (*cycle_amp)[i] + ((*cycle_amp)[i + 1] - (*cycle_amp)[i]) * (c - k) : (*cycle_amp)[i];
  }
  double prescribed_rate(double t) const { return prescribed_amplitude(t) * std::sin(w0 * t); }

  State deriv(const State& y, double t) const {
    if (cycle_amp != nullptr) {
      const double rate = prescribed_rate(t);
      const double common = rate_in + rate + rate_noise;
      return State{rate, 0.0, two_pi_k * (common - lockin * (std::sin(y.psi + beta) + h2 * std::sin(2.0 * y.psi + beta2))),
                   two_pi_k * common};
    }
    // The drive: velocity feedback whose gain the amplitude loop sets, so that the resonator
    // oscillates at its own frequency with its amplitude held near the set point.
    const double amp = std::sqrt(y.th * y.th + y.thd * y.thd / (w0 * w0));
    const double drive_gain = damping * (1.0 + agc_gain * (amp_set_rad - amp) / amp_set_rad) + drive_noise;
    const double thdd = -w0 * w0 * y.th - damping * y.thd + drive_gain * y.thd + force;
    const double s = std::sin(y.psi + beta);
    const double s2 = std::sin(2.0 * y.psi + beta2);
    const double common = rate_in + y.thd + rate_noise;
    return State{y.thd, thdd, two_pi_k * (common - lockin * (s + h2 * s2)), two_pi_k * common};
  }
};

State axpy(const State& y, double a, const State& k) {
  return State{y.th + a * k.th, y.thd + a * k.thd, y.psi + a * k.psi, y.psi0 + a * k.psi0};
}

// ---------------------------------------------------------------------------------------------
// Cubic Hermite interpolant on one step, in the step's fraction x ∈ [0, 1].

struct Hermite {
  double y0, y1, d0, d1;  // values and derivatives (per unit x) at the ends
  double at(double x) const {
    const double x2 = x * x, x3 = x2 * x;
    return (2 * x3 - 3 * x2 + 1) * y0 + (x3 - 2 * x2 + x) * d0 + (-2 * x3 + 3 * x2) * y1 + (x3 - x2) * d1;
  }
  double slope(double x) const {
    const double x2 = x * x;
    return (6 * x2 - 6 * x) * y0 + (3 * x2 - 4 * x + 1) * d0 + (-6 * x2 + 6 * x) * y1 + (3 * x2 - 2 * x) * d1;
  }
  /// Pieces of [0, 1] on which the cubic is monotonic: the slope's roots inside it.
  int breaks(std::array<double, 4>& out) const {
    // slope(x) = a x² + b x + c
    const double a = 6 * y0 + 3 * d0 - 6 * y1 + 3 * d1;
    const double b = -6 * y0 - 4 * d0 + 6 * y1 - 2 * d1;
    const double c = d0;
    int n = 0;
    out[n++] = 0.0;
    std::array<double, 2> r{};
    int nr = 0;
    if (std::abs(a) < 1e-300) {
      if (std::abs(b) > 0) r[nr++] = -c / b;
    } else {
      const double disc = b * b - 4 * a * c;
      if (disc > 0) {
        const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
        r[nr++] = q / a;
        if (q != 0) r[nr++] = c / q;
        if (nr == 2 && r[0] > r[1]) std::swap(r[0], r[1]);
      }
    }
    for (int i = 0; i < nr; ++i) {
      if (r[i] > 0.0 && r[i] < 1.0) out[n++] = r[i];
    }
    out[n++] = 1.0;
    return n;
  }
  /// The x in [lo, hi] where the (monotonic there) cubic equals v: bisection to 1e-15.
  double solve(double v, double lo, double hi) const {
    const bool up = at(hi) > at(lo);
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      if ((at(mid) < v) == up) lo = mid;
      else hi = mid;
    }
    return 0.5 * (lo + hi);
  }
};

// ---------------------------------------------------------------------------------------------
// The PTU file: a MultiHarp-style ("generic") T2 stream.

class PtuWriter {
 public:
  PtuWriter(const std::string& path, double resolution_s, const Params& p) : out_(path, std::ios::binary) {
    if (!out_) throw std::runtime_error("cannot write " + path);
    out_.write("PQTTTR\0\0", 8);
    out_.write("1.0.00\0\0", 8);
    tag_string("File_Comment", "rlgc-independent-sim: " + describe(p));
    tag_string("CreatorSW_Name", "rlgc-independent-sim");
    tag_int("Measurement_Mode", 2);      // T2
    tag_int("Measurement_SubMode", 0);
    tag_int("TTResultFormat_TTTRRecType", kGenericT2);
    tag_int("TTResultFormat_BitsPerRecord", 32);
    records_at_ = tag_int("TTResult_NumberOfRecords", 0);
    tag_float("MeasDesc_GlobalResolution", resolution_s);
    tag_float("MeasDesc_Resolution", resolution_s);
    tag_int("HW_InpChannels", 5);
    tag_empty("Header_End");
  }
  void event(int input, std::uint64_t tick) {
    if (tick < last_tick_) throw std::logic_error("events out of time order");
    last_tick_ = tick;
    const std::uint64_t wrap = tick >> 25U;
    while (wraps_ < wrap) {
      const std::uint64_t n = std::min<std::uint64_t>(wrap - wraps_, 0x1FFFFFFU);
      put(0x80000000U | (0x3FU << 25U) | static_cast<std::uint32_t>(n));
      wraps_ += n;
    }
    put((static_cast<std::uint32_t>(input - 1) << 25U) | static_cast<std::uint32_t>(tick & 0x1FFFFFFU));
    ++events_;
  }
  std::uint64_t events() const { return events_; }
  void finish() {
    flush();
    out_.seekp(static_cast<std::streamoff>(records_at_));
    const auto n = static_cast<std::int64_t>(records_);
    out_.write(reinterpret_cast<const char*>(&n), 8);
    out_.close();
    if (!out_) throw std::runtime_error("writing the PTU file failed");
  }

 private:
  static constexpr std::int64_t kGenericT2 = 0x00010207;
  static std::string describe(const Params& p) {
    std::ostringstream s;
    s << "L " << p.length_m << " m " << p.shape << ", dither " << p.dither_hz << " Hz Q " << p.dither_q << ", lock-in "
      << p.lockin_deg_s << " deg/s, seed " << p.seed;
    return s.str();
  }
  void head(const char* name, std::uint32_t type) {
    std::array<char, 32> id{};
    std::strncpy(id.data(), name, id.size() - 1);
    const std::int32_t idx = -1;
    out_.write(id.data(), 32);
    out_.write(reinterpret_cast<const char*>(&idx), 4);
    out_.write(reinterpret_cast<const char*>(&type), 4);
  }
  std::uint64_t tag_int(const char* name, std::int64_t v) {
    head(name, 0x10000008U);
    const auto at = static_cast<std::uint64_t>(out_.tellp());
    out_.write(reinterpret_cast<const char*>(&v), 8);
    return at;
  }
  void tag_float(const char* name, double v) {
    head(name, 0x20000008U);
    out_.write(reinterpret_cast<const char*>(&v), 8);
  }
  void tag_empty(const char* name) {
    head(name, 0xFFFF0008U);
    const std::int64_t zero = 0;
    out_.write(reinterpret_cast<const char*>(&zero), 8);
  }
  void tag_string(const char* name, const std::string& s) {
    head(name, 0x4001FFFFU);
    std::string padded = s;
    padded.push_back('\0');
    while (padded.size() % 8 != 0) padded.push_back('\0');
    const auto n = static_cast<std::int64_t>(padded.size());
    out_.write(reinterpret_cast<const char*>(&n), 8);
    out_.write(padded.data(), n);
  }
  void put(std::uint32_t r) {
    buf_.push_back(r);
    ++records_;
    if (buf_.size() >= (1U << 16U)) flush();
  }
  void flush() {
    out_.write(reinterpret_cast<const char*>(buf_.data()), static_cast<std::streamsize>(buf_.size() * 4));
    buf_.clear();
  }
  std::ofstream out_;
  std::vector<std::uint32_t> buf_;
  std::uint64_t records_at_ = 0;
  std::uint64_t records_ = 0;
  std::uint64_t events_ = 0;
  std::uint64_t wraps_ = 0;
  std::uint64_t last_tick_ = 0;
};

// ---------------------------------------------------------------------------------------------

/// A comparator level of the beat phase within one fringe, and on which direction of ψ its
/// signal rises.
struct Level {
  double psi;        // in [0, 2π)
  int rising_input;  // input stamped when the signal rises here
  int falling_input;
  bool rises_with_psi;
};

double wrap_2pi(double x) {
  x = std::fmod(x, 2 * kPi);
  return x < 0 ? x + 2 * kPi : x;
}

struct Crossing {
  double t_s;
  int input;
};

int run(const Params& p) {
  const double area = p.shape == "square" ? p.length_m * p.length_m / 16.0 : std::sqrt(3.0) * p.length_m * p.length_m / 36.0;
  const double k_fringes_per_rad = 4.0 * area / (kHeNeWavelength_m * p.length_m);
  Model m{};
  m.w0 = 2 * kPi * p.dither_hz;
  m.damping = m.w0 / p.dither_q;
  m.amp_set_rad = p.dither_rate_deg_s * kDeg / m.w0;
  // Amplitude's approach rate to its set point: (ω₀/2Q)·gain = 1/agc_time.
  m.agc_gain = 2.0 * p.dither_q / (m.w0 * p.agc_time_s);
  m.two_pi_k = 2 * kPi * k_fringes_per_rad;
  m.rate_in = kEarthRate_rad_per_s * std::sin(p.latitude_deg * kDeg);
  m.lockin = p.lockin_deg_s * kDeg;
  m.beta = p.beta_rad;
  m.h2 = p.h2;
  m.beta2 = p.beta2_rad;
  // The drive cancels the damping exactly at the set point, so the amplitude settles there.
  // The drive's gain noise n (1/s, first order with correlation time τₙ) moves the relative
  // amplitude x as dx/dt = −x/T + n/2 (T = agc_time), so var x = (σₙ²/4)·T²τₙ/(T + τₙ); set for
  // the asked RMS. It drives the dither in phase with its motion: amplitude, not phase. The
  // amplitude's rate follows n, continuous but rough within a period (first-order noise; what
  // the edges' angle meets: docs/independent-simulator.md). A white force instead kicks θ̇ by
  // q·dt, moving the amplitude by q·dt/(2ω₀²) in
  // variance (the loop pulls it back at 1/T: var x = q·T/(4ω₀²A²)) and the phase as much: a
  // random walk of the dither's phase and a rate that is rough on every scale.
  const double amp_rad = m.amp_set_rad;
  const double tau_n = 1.0 / (2 * kPi * p.drive_bw_hz);
  const double T = p.agc_time_s;
  const double drive_sigma = 2.0 * p.drive_wander * std::sqrt((T + tau_n) / (T * T * tau_n));
  const double drive_decay = std::exp(-p.noise_step_s / tau_n);
  const double drive_kick = drive_sigma * std::sqrt(1.0 - drive_decay * drive_decay);
  const double q = 4.0 * m.w0 * m.w0 * std::pow(p.force_wander * amp_rad, 2) / T;
  const double force_sigma = std::sqrt(q / p.noise_step_s);
  const double rate_sigma = p.rate_noise_deg_rt_h / kRadPerRtSToDegPerRtH / std::sqrt(p.noise_step_s);

  // Comparator levels. A = sin ψ + a crosses zero where sin ψ = −a: at ψ = asin(−a) (cos ψ > 0:
  // A rises as ψ grows) and π − asin(−a) (falls as ψ grows). B = cos(ψ + δ) + b at ψ + δ =
  // acos(−b) (sin > 0: B falls as ψ grows) and −acos(−b).
  const double la = std::asin(-p.offset_a);
  const double lb = std::acos(-p.offset_b);
  std::array<Level, 4> levels{{{wrap_2pi(la), 1, 2, true},
                               {wrap_2pi(kPi - la), 1, 2, false},
                               {wrap_2pi(lb - p.quad_error_rad), 3, 4, false},
                               {wrap_2pi(-lb - p.quad_error_rad), 3, 4, true}}};

  PtuWriter ptu(p.out, p.resolution_s, p);
  Normal normal(p.seed);

  // Start on the limit cycle at zero angle, rate at its peak; the phases at zero.
  State y{0.0, amp_rad * m.w0, 0.0, 0.0};
  std::vector<double> cycle_amp;
  if (p.dither_model != "resonator") {
    // A prescribed rate A·sin ωt from t = 0: the angle starts at its minimum, −A/ω.
    const auto cycles = static_cast<std::size_t>(std::ceil(p.duration_s * p.dither_hz)) + 3;
    cycle_amp.resize(cycles);
    for (double& a : cycle_amp) a = p.dither_rate_deg_s * kDeg * (1.0 + p.cycle_noise * normal());
    m.cycle_amp = &cycle_amp;
    m.linear = p.dither_model == "linear";
    m.cycle_start = p.cycle_phase_deg / 360.0;
    y = State{-m.prescribed_amplitude(0.0) / m.w0, 0.0, 0.0, 0.0};
  }
  const auto steps_per_noise = static_cast<long>(std::llround(p.noise_step_s / p.step_s));
  const double h = p.noise_step_s / static_cast<double>(steps_per_noise);
  const auto noise_steps = static_cast<long>(std::ceil(p.duration_s / p.noise_step_s));

  std::vector<Crossing> pending;  // one step's crossings, sorted before they are written
  std::vector<double> e_at_cycle;  // the lock-in error at each rising zero of the dither angle
  std::vector<double> cycle_t;     // and when
  double amp_sum = 0.0, amp_sq = 0.0;
  long amp_n = 0;
  double last_zero_t = -1.0;
  std::ofstream zeros_csv;
  if (!p.zeros.empty()) {
    zeros_csv.open(p.zeros);
    if (!zeros_csv) throw std::runtime_error("cannot write " + p.zeros);
    zeros_csv.precision(12);
    zeros_csv << "time_s,rising,lockin_error_rad\n";
  }
  double t = 0.0;
  State k1 = m.deriv(y, 0.0);
  for (long ns = 0; ns < noise_steps; ++ns) {
    m.drive_noise = ns == 0 ? drive_sigma * normal() : drive_decay * m.drive_noise + drive_kick * normal();
    m.force = force_sigma * normal();
    m.rate_noise = rate_sigma > 0 ? rate_sigma * normal() : 0.0;
    k1 = m.deriv(y, t);  // the held inputs changed
    for (long s = 0; s < steps_per_noise; ++s) {
      const State k2 = m.deriv(axpy(y, 0.5 * h, k1), t + 0.5 * h);
      const State k3 = m.deriv(axpy(y, 0.5 * h, k2), t + 0.5 * h);
      const State k4 = m.deriv(axpy(y, h, k3), t + h);
      State y1{y.th + h / 6 * (k1.th + 2 * k2.th + 2 * k3.th + k4.th),
               y.thd + h / 6 * (k1.thd + 2 * k2.thd + 2 * k3.thd + k4.thd),
               y.psi + h / 6 * (k1.psi + 2 * k2.psi + 2 * k3.psi + k4.psi),
               y.psi0 + h / 6 * (k1.psi0 + 2 * k2.psi0 + 2 * k3.psi0 + k4.psi0)};
      const State k1n = m.deriv(y1, t + h);

      // The beat's crossings in this step, on ψ's Hermite cubic.
      const Hermite hp{y.psi, y1.psi, k1.psi * h, k1n.psi * h};
      std::array<double, 4> br{};
      const int nb = hp.breaks(br);
      pending.clear();
      for (int b = 0; b + 1 < nb; ++b) {
        const double x0 = br[static_cast<std::size_t>(b)], x1 = br[static_cast<std::size_t>(b + 1)];
        const double p0 = hp.at(x0), p1 = hp.at(x1);
        const bool up = p1 > p0;
        const double lo = std::min(p0, p1), hi = std::max(p0, p1);
        for (const Level& lv : levels) {
          // Levels lv.psi + 2πn in (lo, hi].
          for (double n = std::ceil((lo - lv.psi) / (2 * kPi)); lv.psi + 2 * kPi * n <= hi; n += 1.0) {
            const double v = lv.psi + 2 * kPi * n;
            if (v <= lo) continue;
            const double x = hp.solve(v, x0, x1);
            const bool rises = lv.rises_with_psi == up;
            pending.push_back({t + x * h, rises ? lv.rising_input : lv.falling_input});
          }
        }
      }
      // The dither angle's zeros: the pick-off's rising ones, and the truth's samples.
      if ((y.th < 0.0) != (y1.th < 0.0)) {
        const Hermite ht{y.th, y1.th, k1.th * h, k1n.th * h};
        const double x = ht.solve(0.0, 0.0, 1.0);
        const double tz = t + x * h;
        const double rate = std::abs(ht.slope(x) / h);
        const Hermite he{y.psi - y.psi0, y1.psi - y1.psi0, (k1.psi - k1.psi0) * h, (k1n.psi - k1n.psi0) * h};
        if (zeros_csv.is_open()) zeros_csv << tz << ',' << (y1.th > y.th ? 1 : 0) << ',' << he.at(x) << '\n';
        if (y1.th > y.th) {
          if (p.pickoff) pending.push_back({tz, 5});
          e_at_cycle.push_back(he.at(x));
          cycle_t.push_back(tz);
          if (last_zero_t >= 0.0 && tz > 1.0) {  // the first second: the loop settling
            amp_sum += rate;
            amp_sq += rate * rate;
            ++amp_n;
          }
          last_zero_t = tz;
        }
      }
      std::sort(pending.begin(), pending.end(), [](const Crossing& a, const Crossing& b) { return a.t_s < b.t_s; });
      for (const Crossing& c : pending) ptu.event(c.input, static_cast<std::uint64_t>(std::floor(c.t_s / p.resolution_s)));
      y = y1;
      k1 = k1n;
      t += h;
    }
  }
  ptu.finish();

  // Truth: the per-cycle increments of the lock-in error.
  const double f_meas = cycle_t.size() > 2 ? static_cast<double>(cycle_t.size() - 1) / (cycle_t.back() - cycle_t.front()) : 0.0;
  double s = 0.0, ss = 0.0;
  long n = 0;
  for (std::size_t i = 1; i < e_at_cycle.size(); ++i) {
    const double d = e_at_cycle[i] - e_at_cycle[i - 1];
    s += d;
    ss += d * d;
    ++n;
  }
  const double mean_inc = n > 0 ? s / static_cast<double>(n) : 0.0;
  const double sd_inc = n > 1 ? std::sqrt((ss - s * mean_inc) / static_cast<double>(n - 1)) : 0.0;
  const double rw_rad_rt_s = sd_inc / m.two_pi_k * std::sqrt(f_meas);
  const double mean_rate = amp_n > 0 ? amp_sum / static_cast<double>(amp_n) : 0.0;
  const double rms_rate = amp_n > 1 ? std::sqrt(amp_sq / static_cast<double>(amp_n) - mean_rate * mean_rate) : 0.0;
  // Eq. 6 at the dither's measured mean peak rate, for the first-order term alone.
  const double eq6 = m.lockin * std::sqrt(kHeNeWavelength_m * p.length_m / (8 * kPi * area * mean_rate));

  std::ofstream tj(p.truth);
  tj.precision(10);
  tj << "{\n"
     << "  \"simulator\": \"rlgc-independent-sim\",\n"
     << "  \"duration_s\": " << t << ",\n"
     << "  \"events\": " << ptu.events() << ",\n"
     << "  \"scale_factor_fringes_per_rad\": " << k_fringes_per_rad << ",\n"
     << "  \"input_rate_deg_per_h\": " << m.rate_in / kDeg * 3600.0 << ",\n"
     << "  \"dither_freq_hz\": " << f_meas << ",\n"
     << "  \"dither_peak_rate_deg_per_s\": " << mean_rate / kDeg << ",\n"
     << "  \"dither_peak_rate_rms_relative\": " << (mean_rate > 0 ? rms_rate / mean_rate : 0.0) << ",\n"
     << "  \"cycles\": " << cycle_t.size() << ",\n"
     << "  \"lockin_rw_deg_per_rt_h\": " << rw_rad_rt_s * kRadPerRtSToDegPerRtH << ",\n"
     << "  \"eq6_first_order_deg_per_rt_h\": " << eq6 * kRadPerRtSToDegPerRtH << ",\n"
     << "  \"rate_noise_deg_per_rt_h\": " << p.rate_noise_deg_rt_h << ",\n"
     << "  \"lockin_error_drift_rad_per_s\": " << mean_inc * f_meas << "\n"
     << "}\n";
  if (!tj) throw std::runtime_error("cannot write " + p.truth);
  std::cerr << "rlgc-independent-sim: " << ptu.events() << " events over " << t << " s; dither " << f_meas
            << " Hz; lock-in walk " << rw_rad_rt_s * kRadPerRtSToDegPerRtH << " deg/rt-h (eq. 6 first order "
            << eq6 * kRadPerRtSToDegPerRtH << ")\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::cerr << "rlgc-independent-sim: " << e.what() << "\n";
    return 2;
  }
}
