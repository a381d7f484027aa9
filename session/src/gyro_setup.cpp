// SPDX-License-Identifier: GPL-3.0-or-later
#include "gyro_setup.hpp"

#include <algorithm>
#include <map>

#include <fmt/format.h>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session::detail {
namespace {

std::string show(double v) { return fmt::format("{}", v); }
std::string show(int v) { return fmt::format("{}", v); }
std::string show(std::uint32_t v) { return fmt::format("{}", v); }
std::string show(bool v) { return v ? "true" : "false"; }
std::string show(const std::string& v) { return "'" + v + "'"; }
std::string show(CavityShape v) { return std::string(to_string(v)); }
std::string show(DecodeMode v) { return std::string(to_string(v)); }
std::string show(EstimatorKind v) { return std::string(to_string(v)); }
std::string show(calib::KSource v) { return std::string(calib::to_string(v)); }

/// The effective profile being built, and which layer set each of its values.
class Layers {
 public:
  explicit Layers(std::string gyro) : gyro_(std::move(gyro)) {}

  void apply(const calib::GyroProfile& layer, const std::string& layer_name, std::vector<std::string>& notes) {
    const bool geometry_changed = (layer.gyro.shape || layer.gyro.perimeter_m) && !layer.gyro.k_fringes_per_rad;
    calib::for_each_field(profile_, layer, [&](const char* key, auto& into, const auto& from) {
      if (!from) return;
      const auto old_origin = origin_.find(key);
      if (into && *into != *from && old_origin != origin_.end()) {
        notes.push_back(fmt::format("gyro {}: {} = {} from {} overrides {} from {}", gyro_, key, show(*from), layer_name,
                                    show(*into), old_origin->second));
      }
      into = from;
      origin_[key] = layer_name;
    });
    if (!layer.calibration.recordings.empty()) profile_.calibration.recordings = layer.calibration.recordings;
    // New geometry without a K of its own: K follows the geometry, not a lower layer's K.
    if (geometry_changed && profile_.gyro.k_fringes_per_rad) {
      const double k_before = *profile_.gyro.k_fringes_per_rad;
      const std::string k_origin = origin_["gyro.k_fringes_per_rad"];
      profile_.gyro.k_fringes_per_rad.reset();
      profile_.gyro.k_source.reset();
      origin_.erase("gyro.k_fringes_per_rad");
      origin_.erase("gyro.k_source");
      const double k_now = profile_.effective_k_fringes_per_rad();
      if (k_now != k_before) {
        notes.push_back(fmt::format("gyro {}: K = {:.6g} fringes/rad from the geometry given by {} replaces K = {:.6g} from {}",
                                    gyro_, k_now, layer_name, k_before, k_origin));
      }
    }
  }

  [[nodiscard]] calib::GyroProfile& profile() { return profile_; }

 private:
  std::string gyro_;
  calib::GyroProfile profile_;
  std::map<std::string, std::string> origin_;
};

bool matches(const calib::GyroProfile& p, const GyroSlot& slot, std::size_t group, const std::string& card_serial) {
  if (p.readout.card && !card_serial.empty() && *p.readout.card == card_serial) {
    return p.readout.group.value_or(0) == group;
  }
  return p.gyro.serial == slot.name || (!slot.described.gyro.serial.empty() && p.gyro.serial == slot.described.gyro.serial);
}

std::string slot_names(const std::vector<GyroSlot>& slots) {
  std::vector<std::string> names;
  for (const GyroSlot& s : slots) names.push_back(s.name);
  return fmt::format("{}", fmt::join(names, ", "));
}

/// Newer first: the calibration date when both have one, else the file name
/// (SERIAL-YYYYMMDD.toml sorts by date).
bool newer(const calib::LoadedProfile& a, const calib::LoadedProfile& b) {
  const auto& da = a.profile.calibration.date_utc;
  const auto& db = b.profile.calibration.date_utc;
  if (da && db && *da != *db) return *da > *db;
  return a.source > b.source;
}

}  // namespace

GyroCompensatorConfig compensator_config(const calib::GyroProfile& effective, const CompensatorSpec& spec) {
  calib::GyroProfile p = effective;
  calib::GyroProfile over;
  over.estimator = spec.estimator;
  calib::for_each_field(p, over, [](const char*, auto& into, const auto& from) {
    if (from) into = from;
  });
  GyroCompensatorConfig c;
  c.estimator = p.effective_estimator();
  c.k_fringes_per_rad = p.effective_k_fringes_per_rad();
  c.dither_freq_hz = p.effective_dither_freq_hz();
  c.mode = p.effective_decode();
  c.capture_crossings = spec.capture_crossings;
  // A profile with Ω_L and β starts the model from them: no learning phase. Not from a β
  // that drifted while the gyro was calibrated: by now it stands anywhere, and a prior of a
  // memory's weight at the wrong β costs more than the warm-up (a drifting-β gyro replayed
  // with such a prior: truth RW 1.6e-4 deg/√h against 3.6e-5 learning afresh).
  if (p.lockin.warm_starts() && c.estimator.kind == EstimatorKind::model) {
    LockinPrior prior;
    prior.lockin_rad_per_s = deg_per_s_to_rad_per_s(*p.lockin.rate_deg_per_s);
    prior.beta_rad = *p.lockin.beta_rad;
    prior.weight_turnarounds = c.estimator.forgetting < 1.0 ? 1.0 / (1.0 - c.estimator.forgetting) : 1e6;
    prior.curvature_rad_per_s2 = turnaround_curvature_rad_per_s2(
        c.k_fringes_per_rad, deg_per_s_to_rad_per_s(p.effective_dither_peak_rate_deg_per_s()), c.dither_freq_hz);
    c.lockin_prior = prior;
  }
  return c;
}

std::vector<ResolvedGyro> resolve_gyros(const std::vector<GyroSlot>& slots, const std::string& card_serial,
                                        const SessionConfig& config,
                                        const std::vector<calib::LoadedProfile>& given,
                                        const std::vector<calib::LoadedProfile>& from_dir,
                                        std::vector<std::string>& notes) {
  // Every profile given must find its gyro, and no gyro may get two.
  std::vector<const calib::LoadedProfile*> chosen(slots.size(), nullptr);
  for (const calib::LoadedProfile& lp : given) {
    bool found = false;
    for (std::size_t g = 0; g < slots.size(); ++g) {
      if (!matches(lp.profile, slots[g], g, card_serial)) continue;
      if (chosen[g] != nullptr) {
        throw SessionError(ErrorKind::config,
                           fmt::format("profile {} and {} both describe gyro {}", chosen[g]->source, lp.source,
                                       slots[g].name),
                           "profile");
      }
      chosen[g] = &lp;
      found = true;
      break;
    }
    if (!found) {
      throw SessionError(ErrorKind::config,
                         fmt::format("profile {}: gyro {} is not on this source (its gyros: {}){}", lp.source,
                                     lp.profile.gyro.serial, slot_names(slots),
                                     card_serial.empty() ? ""
                                                         : fmt::format("; to tie the profile to card {}, set "
                                                                       "[readout] card = \"{}\" and group",
                                                                       card_serial, card_serial)),
                         "profile");
    }
  }
  for (std::size_t g = 0; g < slots.size(); ++g) {
    if (chosen[g] != nullptr) continue;
    std::vector<const calib::LoadedProfile*> candidates;
    for (const calib::LoadedProfile& lp : from_dir) {
      if (matches(lp.profile, slots[g], g, card_serial)) candidates.push_back(&lp);
    }
    if (candidates.empty()) continue;
    std::sort(candidates.begin(), candidates.end(), [](auto* a, auto* b) { return newer(*a, *b); });
    chosen[g] = candidates.front();
    notes.push_back(fmt::format("gyro {}: profile {}{}", slots[g].name, candidates.front()->source,
                                candidates.size() > 1 ? fmt::format(" (the newest of {})", candidates.size()) : ""));
  }

  std::vector<ResolvedGyro> out;
  for (std::size_t g = 0; g < slots.size(); ++g) {
    const GyroSlot& slot = slots[g];
    const calib::LoadedProfile* profile = chosen[g];
    ResolvedGyro r;
    r.slot = slot.name;
    r.serial = profile != nullptr ? profile->profile.gyro.serial
               : !slot.described.gyro.serial.empty() ? slot.described.gyro.serial
                                                     : slot.name;
    Layers layers(r.serial);
    if (!slot.described_by.empty()) layers.apply(slot.described, slot.described_by, notes);
    if (profile != nullptr) {
      layers.apply(profile->profile, "profile " + profile->source, notes);
      r.profile_source = profile->source;
      r.profile_source_hash = profile->hash;
    }
    layers.apply(config.overrides, "the flags", notes);
    calib::GyroProfile& p = layers.profile();
    p.gyro.serial = r.serial;
    // The estimator first: its messages name the setting ("fit must be …"), which a front
    // end maps to its own flag.
    for (const CompensatorSpec& spec : config.compensators) {
      GyroCompensatorConfig c = compensator_config(p, spec);
      c.angle_source = spec.angle_source.value_or(config.angle_source);
      c.pickoff_smoothing.half_width_periods = config.pickoff_fit_periods;
      if (const std::string why = c.estimator.validate(); !why.empty()) {
        throw SessionError(ErrorKind::config, why, why.substr(0, why.find_first_of(" :(")));
      }
      if (c.mode == DecodeMode::single_channel && c.estimator.kind != EstimatorKind::none) {
        throw SessionError(ErrorKind::config,
                           "channels single: the compensator needs quadrature (A and B); use the estimator none "
                           "to study the single-channel readout",
                           "channels");
      }
      r.compensators.push_back(c);
    }
    if (p.lockin.rate_deg_per_s && p.lockin.beta_rad && !p.lockin.warm_starts() &&
        std::any_of(r.compensators.begin(), r.compensators.end(),
                    [](const GyroCompensatorConfig& c) { return c.estimator.kind == EstimatorKind::model; })) {
      notes.push_back(fmt::format("gyro {}: β drifted by {:+.3g} rad per hour while it was calibrated: the model learns "
                                  "Ω_L and β afresh rather than starting from the profile's",
                                  r.serial, *p.lockin.beta_drift_rad_per_h));
    }
    if (const std::string why = p.validate(); !why.empty()) {
      throw SessionError(ErrorKind::config, fmt::format("gyro {}: {}", r.serial, why), "profile");
    }
    r.profile = calib::complete(p);
    r.latitude_deg = config.latitude_deg ? *config.latitude_deg
                                         : slot.latitude_deg.value_or(defaults::kLatitude_deg);
    out.push_back(std::move(r));
  }
  for (const calib::LoadedProfile& lp : given) {
    for (const std::string& w : lp.warnings) notes.push_back(w);
  }
  for (const calib::LoadedProfile& lp : from_dir) {
    if (std::find(chosen.begin(), chosen.end(), &lp) == chosen.end()) continue;
    for (const std::string& w : lp.warnings) notes.push_back(w);
  }
  return out;
}

}  // namespace rlgc::session::detail
