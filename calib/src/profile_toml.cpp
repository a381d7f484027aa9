// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/profile_toml.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <xxhash.h>

#include "rlgc/core/version.hpp"

namespace rlgc::calib {
namespace {

std::string_view node_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date or time";
  }
}

/// Reads one file's values, knowing where each is so that every error can say it.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const toml::node& at, const std::string& what) const {
    const toml::source_position p = at.source().begin;
    throw ProfileError(file_, p.line, p.column, what);
  }
  /// A warning at the key itself (a node's place is its value's).
  void warn(const toml::key& at, const std::string& what) {
    const toml::source_position p = at.source().begin;
    warnings_.push_back(fmt::format("{}:{}:{}: {}", file_, p.line, p.column, what));
  }

  double number(const toml::node& n, const std::string& key) const {
    if (const auto v = n.value_exact<double>()) return check_finite(n, key, *v);
    if (const auto v = n.value_exact<std::int64_t>()) return static_cast<double>(*v);
    fail(n, fmt::format("{} must be a number (got {})", key, node_type_name(n)));
  }
  std::string string(const toml::node& n, const std::string& key) const {
    if (const auto v = n.value_exact<std::string>()) return *v;
    fail(n, fmt::format("{} must be a string (got {})", key, node_type_name(n)));
  }
  bool boolean(const toml::node& n, const std::string& key) const {
    if (const auto v = n.value_exact<bool>()) return *v;
    fail(n, fmt::format("{} must be true or false (got {})", key, node_type_name(n)));
  }
  std::int64_t integer(const toml::node& n, const std::string& key) const {
    if (const auto v = n.value_exact<std::int64_t>()) return *v;
    fail(n, fmt::format("{} must be an integer (got {})", key, node_type_name(n)));
  }
  int small_int(const toml::node& n, const std::string& key) const {
    const std::int64_t v = integer(n, key);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
      fail(n, fmt::format("{} is out of range ({})", key, v));
    }
    return static_cast<int>(v);
  }
  std::uint32_t channel(const toml::node& n, const std::string& key) const {
    const std::int64_t v = integer(n, key);
    if (v < 0 || v > 0xFFFF) fail(n, fmt::format("{} must be a channel number 0..65535 (got {})", key, v));
    return static_cast<std::uint32_t>(v);
  }
  template <typename Enum, typename Parse>
  Enum choice(const toml::node& n, const std::string& key, Parse parse, const char* allowed) const {
    const std::string s = string(n, key);
    if (const auto e = parse(s)) return *e;
    fail(n, fmt::format("{} must be {} (got '{}')", key, allowed, s));
  }

  [[nodiscard]] std::vector<std::string> take_warnings() { return std::move(warnings_); }
  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  double check_finite(const toml::node& n, const std::string& key, double v) const {
    if (!std::isfinite(v)) fail(n, fmt::format("{} must be finite (got {})", key, v));
    return v;
  }

  std::string file_;
  std::vector<std::string> warnings_;
};

using KeyHandler = std::function<void(Reader&, const toml::node&, const std::string& key)>;
using Section = std::map<std::string, KeyHandler, std::less<>>;

/// The keys of every section and what each one sets.
std::map<std::string, Section, std::less<>> sections(GyroProfile& p) {
  std::map<std::string, Section, std::less<>> s;
  GyroSection& g = p.gyro;
  s["gyro"] = {
      {"serial", [&g](Reader& r, const toml::node& n, const std::string& k) { g.serial = r.string(n, k); }},
      {"shape",
       [&g](Reader& r, const toml::node& n, const std::string& k) {
         g.shape = r.choice<CavityShape>(n, k, parse_cavity_shape, "triangle or square");
       }},
      {"perimeter_m", [&g](Reader& r, const toml::node& n, const std::string& k) { g.perimeter_m = r.number(n, k); }},
      {"k_fringes_per_rad",
       [&g](Reader& r, const toml::node& n, const std::string& k) { g.k_fringes_per_rad = r.number(n, k); }},
      {"k_source",
       [&g](Reader& r, const toml::node& n, const std::string& k) {
         g.k_source = r.choice<KSource>(n, k, parse_k_source, "geometry, calibration or datasheet");
       }},
      {"dither_freq_hz",
       [&g](Reader& r, const toml::node& n, const std::string& k) { g.dither_freq_hz = r.number(n, k); }},
      {"dither_peak_rate_deg_per_s",
       [&g](Reader& r, const toml::node& n, const std::string& k) { g.dither_peak_rate_deg_per_s = r.number(n, k); }},
  };
  ReadoutSection& ro = p.readout;
  s["readout"] = {
      {"decode",
       [&ro](Reader& r, const toml::node& n, const std::string& k) {
         ro.decode = r.choice<DecodeMode>(n, k, parse_decode_mode, "quadrature or single_channel");
       }},
      {"card", [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.card = r.string(n, k); }},
      {"group", [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.group = r.channel(n, k); }},
      {"channel_a", [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.channel_a = r.channel(n, k); }},
      {"channel_b", [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.channel_b = r.channel(n, k); }},
      {"channel_pickoff",
       [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.channel_pickoff = r.channel(n, k); }},
      {"threshold_a_mv",
       [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.threshold_a_mv = r.number(n, k); }},
      {"threshold_b_mv",
       [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.threshold_b_mv = r.number(n, k); }},
      {"threshold_pickoff_mv",
       [&ro](Reader& r, const toml::node& n, const std::string& k) { ro.threshold_pickoff_mv = r.number(n, k); }},
  };
  EstimatorSection& e = p.estimator;
  s["estimator"] = {
      {"kind",
       [&e](Reader& r, const toml::node& n, const std::string& k) {
         e.kind = r.choice<EstimatorKind>(n, k, parse_estimator, "none, paper, joint or model");
       }},
      {"skip", [&e](Reader& r, const toml::node& n, const std::string& k) { e.skip = r.small_int(n, k); }},
      {"fit", [&e](Reader& r, const toml::node& n, const std::string& k) { e.fit = r.small_int(n, k); }},
      {"paper_points",
       [&e](Reader& r, const toml::node& n, const std::string& k) { e.paper_points = r.small_int(n, k); }},
      {"paper_zero_crossings_only",
       [&e](Reader& r, const toml::node& n, const std::string& k) { e.paper_zero_crossings_only = r.boolean(n, k); }},
      {"forgetting", [&e](Reader& r, const toml::node& n, const std::string& k) { e.forgetting = r.number(n, k); }},
      {"warmup", [&e](Reader& r, const toml::node& n, const std::string& k) { e.warmup = r.small_int(n, k); }},
      {"harmonics", [&e](Reader& r, const toml::node& n, const std::string& k) { e.harmonics = r.small_int(n, k); }},
      {"adaptive_memory",
       [&e](Reader& r, const toml::node& n, const std::string& k) { e.adaptive_memory = r.boolean(n, k); }},
      {"consistency_check",
       [&e](Reader& r, const toml::node& n, const std::string& k) { e.consistency_check = r.boolean(n, k); }},
  };
  LockinSection& l = p.lockin;
  s["lockin"] = {
      {"rate_deg_per_s", [&l](Reader& r, const toml::node& n, const std::string& k) { l.rate_deg_per_s = r.number(n, k); }},
      {"rate_sigma_deg_per_s",
       [&l](Reader& r, const toml::node& n, const std::string& k) { l.rate_sigma_deg_per_s = r.number(n, k); }},
      {"beta_rad", [&l](Reader& r, const toml::node& n, const std::string& k) { l.beta_rad = r.number(n, k); }},
      {"beta_sigma_rad", [&l](Reader& r, const toml::node& n, const std::string& k) { l.beta_sigma_rad = r.number(n, k); }},
      {"beta_drift_rad_per_h",
       [&l](Reader& r, const toml::node& n, const std::string& k) { l.beta_drift_rad_per_h = r.number(n, k); }},
      {"beta_drift_sigma_rad_per_h",
       [&l](Reader& r, const toml::node& n, const std::string& k) { l.beta_drift_sigma_rad_per_h = r.number(n, k); }},
  };
  CalibrationSection& c = p.calibration;
  s["calibration"] = {
      {"date_utc", [&c](Reader& r, const toml::node& n, const std::string& k) { c.date_utc = r.string(n, k); }},
      {"software", [&c](Reader& r, const toml::node& n, const std::string& k) { c.software = r.string(n, k); }},
      {"method", [&c](Reader& r, const toml::node& n, const std::string& k) { c.method = r.string(n, k); }},
      {"train_fraction",
       [&c](Reader& r, const toml::node& n, const std::string& k) { c.train_fraction = r.number(n, k); }},
      {"data_s", [&c](Reader& r, const toml::node& n, const std::string& k) { c.data_s = r.number(n, k); }},
      {"recordings",
       [&c](Reader& r, const toml::node& n, const std::string& k) {
         const toml::array* a = n.as_array();
         if (a == nullptr) r.fail(n, fmt::format("{} must be an array of strings (got {})", k, node_type_name(n)));
         c.recordings.clear();
         for (const toml::node& item : *a) c.recordings.push_back(r.string(item, k + "[]"));
       }},
  };
  QualitySection& q = p.quality;
  auto quality_number = [](std::optional<double>& field) {
    return [&field](Reader& r, const toml::node& n, const std::string& k) { field = r.number(n, k); };
  };
  s["quality"] = {
      {"arw_train_deg_rth", quality_number(q.arw_train_deg_rth)},
      {"arw_test_deg_rth", quality_number(q.arw_test_deg_rth)},
      {"arw_test_lo_deg_rth", quality_number(q.arw_test_lo_deg_rth)},
      {"arw_test_hi_deg_rth", quality_number(q.arw_test_hi_deg_rth)},
      {"arw_uncompensated_deg_rth", quality_number(q.arw_uncompensated_deg_rth)},
      {"dither_freq_measured_hz", quality_number(q.dither_freq_measured_hz)},
      {"dither_peak_rate_measured_deg_per_s", quality_number(q.dither_peak_rate_measured_deg_per_s)},
  };
  return s;
}

/// A TOML float that reads back as the same double, in its shortest form ("0.1", "100.0").
std::string toml_float(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(const std::string& v) {
  std::ostringstream os;
  os << toml::value<std::string>(v);
  return os.str();
}

}  // namespace

ProfileError::ProfileError(std::string file, std::uint32_t line, std::uint32_t column, const std::string& what)
    : std::runtime_error(line > 0 ? fmt::format("{}:{}:{}: {}", file, line, column, what) : fmt::format("{}: {}", file, what)),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

LoadedProfile parse_profile(std::string_view text, const std::string& source) {
  toml::table doc;
  try {
    doc = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw ProfileError(source, e.source().begin.line, e.source().begin.column,
                       fmt::format("not valid TOML: {}", e.description()));
  }
  Reader reader(source);
  const toml::node* schema = doc.get("schema");
  if (schema == nullptr) {
    throw ProfileError(source, 0, 0, fmt::format("no 'schema' key: not an rlgc gyro profile (expected schema = \"{}\")",
                                                 kProfileSchema));
  }
  if (const std::string name = reader.string(*schema, "schema"); name != kProfileSchema) {
    reader.fail(*schema, fmt::format("schema is '{}', not '{}': not an rlgc gyro profile", name, kProfileSchema));
  }
  const toml::node* version = doc.get("schema_version");
  if (version == nullptr) throw ProfileError(source, 0, 0, "no 'schema_version' key");
  const std::int64_t v = reader.integer(*version, "schema_version");
  if (v > kProfileSchemaVersion) {
    reader.fail(*version, fmt::format("written for gyro-profile schema version {}; {} reads version {} and older: "
                                      "use a newer rlgc",
                                      v, kSoftwareVersion, kProfileSchemaVersion));
  }
  if (v < 1) reader.fail(*version, fmt::format("schema_version must be >= 1 (got {})", v));

  LoadedProfile out;
  auto known = sections(out.profile);
  for (const auto& [key, node] : doc) {
    const std::string_view k = key.str();
    if (k == "schema" || k == "schema_version") continue;
    const auto section = known.find(k);
    if (section == known.end()) {
      reader.warn(key, fmt::format("unknown key '{}' (ignored)", k));
      continue;
    }
    const toml::table* table = node.as_table();
    if (table == nullptr) reader.fail(node, fmt::format("{} must be a table ([{}])", k, k));
    for (const auto& [inner, value] : *table) {
      const std::string path = fmt::format("{}.{}", k, inner.str());
      const auto handler = section->second.find(inner.str());
      if (handler == section->second.end()) {
        reader.warn(inner, fmt::format("unknown key '{}' (ignored)", path));
        continue;
      }
      handler->second(reader, value, path);
    }
  }
  const GyroProfile& p = out.profile;
  if (p.gyro.serial.empty()) {
    const toml::node* g = doc.get("gyro");
    if (g == nullptr) throw ProfileError(source, 0, 0, "no [gyro] table: a profile names its gyro (gyro.serial)");
    reader.fail(*g, "gyro.serial is missing: a profile names its gyro");
  }
  if (const std::string why = p.validate(); !why.empty()) {
    // Point at the key the problem names, else at its section.
    const std::string key = why.substr(0, why.find_first_of(" :"));
    const toml::node* at = doc.at_path(key).node();
    if (at == nullptr) at = doc.get(key.substr(0, key.find('.')));
    if (at != nullptr) reader.fail(*at, why);
    throw ProfileError(source, 0, 0, why);
  }
  out.source = source;
  out.text = std::string(text);
  out.hash = profile_hash(text);
  out.warnings = reader.take_warnings();
  return out;
}

LoadedProfile load_profile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ProfileError(path.string(), 0, 0, "cannot open the profile");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ProfileError(path.string(), 0, 0, "cannot read the profile");
  return parse_profile(text.str(), path.string());
}

std::vector<LoadedProfile> load_profile_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw ProfileError(dir.string(), 0, 0, "not a directory");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  if (ec) throw ProfileError(dir.string(), 0, 0, ec.message());
  std::sort(files.begin(), files.end());
  std::vector<LoadedProfile> out;
  out.reserve(files.size());
  for (const auto& f : files) out.push_back(load_profile(f));
  return out;
}

std::string to_toml(const GyroProfile& p) {
  std::string s;
  auto line = [&s](const std::string& key, const std::string& value, std::string_view comment = {}) {
    s += comment.empty() ? fmt::format("{} = {}\n", key, value) : fmt::format("{} = {}  # {}\n", key, value, comment);
  };
  // A value that is not finite was not measured: it is left out, never written as nan.
  auto num = [&](const char* key, const std::optional<double>& v, std::string_view comment = {}) {
    if (v && std::isfinite(*v)) line(key, toml_float(*v), comment);
  };
  auto integer = [&](const char* key, const auto& v, std::string_view comment = {}) {
    if (v) line(key, fmt::format("{}", *v), comment);
  };
  auto str = [&](const char* key, const std::optional<std::string>& v, std::string_view comment = {}) {
    if (v) line(key, toml_string(*v), comment);
  };
  s += fmt::format("# rlgc gyro profile (docs/gyro-profile.md). Written by {}.\n", kSoftwareVersion);
  s += "# A session layers its flags over this file, this file over a recording's own\n"
       "# description, and that over the documented defaults.\n";
  line("schema", toml_string(kProfileSchema));
  line("schema_version", fmt::format("{}", kProfileSchemaVersion));

  s += "\n[gyro]\n";
  line("serial", toml_string(p.gyro.serial));
  if (p.gyro.shape) line("shape", toml_string(std::string(to_string(*p.gyro.shape))), "triangle | square");
  num("perimeter_m", p.gyro.perimeter_m, "cavity perimeter L");
  num("k_fringes_per_rad", p.gyro.k_fringes_per_rad, "scale factor K; absent: 4A/(λL) from the geometry");
  if (p.gyro.k_source) {
    line("k_source", toml_string(std::string(to_string(*p.gyro.k_source))), "geometry | calibration | datasheet");
  }
  num("dither_freq_hz", p.gyro.dither_freq_hz, "nominal dither frequency");
  num("dither_peak_rate_deg_per_s", p.gyro.dither_peak_rate_deg_per_s, "mean peak dither rate");

  const ReadoutSection& r = p.readout;
  if (r.decode || r.card || r.group || r.channel_a || r.channel_b || r.channel_pickoff || r.threshold_a_mv ||
      r.threshold_b_mv || r.threshold_pickoff_mv) {
    s += "\n[readout]\n";
    if (r.decode) line("decode", toml_string(std::string(to_string(*r.decode))), "quadrature | single_channel");
    str("card", r.card, "serial of the counter card the gyro is wired to");
    integer("group", r.group, "the gyro's channel group on that card");
    integer("channel_a", r.channel_a);
    integer("channel_b", r.channel_b);
    integer("channel_pickoff", r.channel_pickoff, "dither pick-off; absent: none wired");
    num("threshold_a_mv", r.threshold_a_mv, "comparator threshold");
    num("threshold_b_mv", r.threshold_b_mv);
    num("threshold_pickoff_mv", r.threshold_pickoff_mv);
  }

  const EstimatorSection& e = p.estimator;
  if (e.kind || e.skip || e.fit || e.paper_points || e.paper_zero_crossings_only || e.forgetting || e.warmup || e.harmonics ||
      e.adaptive_memory || e.consistency_check) {
    s += "\n[estimator]\n";
    if (e.kind) line("kind", toml_string(std::string(to_string(*e.kind))), "none | paper | joint | model");
    integer("skip", e.skip, "crossings nearest the turnaround skipped per side");
    integer("fit", e.fit, "crossings fitted per side");
    integer("paper_points", e.paper_points);
    if (e.paper_zero_crossings_only) line("paper_zero_crossings_only", *e.paper_zero_crossings_only ? "true" : "false");
    num("forgetting", e.forgetting, "model: forgetting factor, memory ≈ 1/(1-λ) turnarounds");
    integer("warmup", e.warmup, "model: turnarounds learned before its prediction is applied");
    integer("harmonics", e.harmonics, "model: lock-in harmonics it carries (1: the first-order term)");
    if (e.adaptive_memory) line("adaptive_memory", *e.adaptive_memory ? "true" : "false", "model: a bank of memories follows drift");
    if (e.consistency_check) {
      line("consistency_check", *e.consistency_check ? "true" : "false", "model: blend or fall back when it disagrees with the fits");
    }
  }

  const LockinSection& l = p.lockin;
  if (l.rate_deg_per_s || l.rate_sigma_deg_per_s || l.beta_rad || l.beta_sigma_rad || l.beta_drift_rad_per_h ||
      l.beta_drift_sigma_rad_per_h) {
    s += "\n[lockin]\n";
    num("rate_deg_per_s", l.rate_deg_per_s, "Ω_L");
    num("rate_sigma_deg_per_s", l.rate_sigma_deg_per_s, "1σ");
    num("beta_rad", l.beta_rad, "β, backscatter phase");
    num("beta_sigma_rad", l.beta_sigma_rad, "1σ");
    num("beta_drift_rad_per_h", l.beta_drift_rad_per_h, "β's drift while calibrated");
    num("beta_drift_sigma_rad_per_h", l.beta_drift_sigma_rad_per_h, "1σ");
  }

  const CalibrationSection& c = p.calibration;
  if (c.date_utc || c.software || c.method || c.train_fraction || c.data_s || !c.recordings.empty()) {
    s += "\n[calibration]\n";
    str("date_utc", c.date_utc);
    str("software", c.software);
    str("method", c.method);
    num("train_fraction", c.train_fraction);
    num("data_s", c.data_s, "seconds of data the calibration used");
    if (!c.recordings.empty()) {
      std::vector<std::string> quoted;
      for (const std::string& f : c.recordings) quoted.push_back(toml_string(f));
      line("recordings", fmt::format("[{}]", fmt::join(quoted, ", ")));
    }
  }

  const QualitySection& q = p.quality;
  if (q.arw_train_deg_rth || q.arw_test_deg_rth || q.arw_test_lo_deg_rth || q.arw_test_hi_deg_rth ||
      q.arw_uncompensated_deg_rth || q.dither_freq_measured_hz || q.dither_peak_rate_measured_deg_per_s) {
    s += "\n[quality]\n";
    num("arw_train_deg_rth", q.arw_train_deg_rth);
    num("arw_test_deg_rth", q.arw_test_deg_rth);
    num("arw_test_lo_deg_rth", q.arw_test_lo_deg_rth);
    num("arw_test_hi_deg_rth", q.arw_test_hi_deg_rth);
    num("arw_uncompensated_deg_rth", q.arw_uncompensated_deg_rth);
    num("dither_freq_measured_hz", q.dither_freq_measured_hz);
    num("dither_peak_rate_measured_deg_per_s", q.dither_peak_rate_measured_deg_per_s);
  }
  return s;
}

std::string profile_hash(std::string_view text) {
  return fmt::format("{:016x}", XXH3_64bits(text.data(), text.size()));
}

std::string profile_file_name(const std::string& serial, const std::string& date_yyyymmdd) {
  std::string safe = serial;
  for (char& ch : safe) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '-' ||
                    ch == '_' || ch == '.';
    if (!ok) ch = '_';
  }
  return fmt::format("{}-{}.toml", safe, date_yyyymmdd);
}

}  // namespace rlgc::calib
