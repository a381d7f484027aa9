// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Each gyro's effective profile, in layers: the front end's flags over the gyro's profile
// file over what the source says of it (a recording's metadata, the virtual gyro's physics)
// over the documented defaults. Every value a higher layer changes is noted once.
#include <optional>
#include <string>
#include <vector>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/session/session_config.hpp"
#include "rlgc/session/session_observer.hpp"

namespace rlgc::session::detail {

/// What the source says of one of its channel groups.
struct GyroSlot {
  std::string name;               ///< "SIM-0", "SN1234/g0", "PTU-0", a recording's gyro serial
  calib::GyroProfile described;   ///< the source's layer (empty for a card: it knows no gyro)
  std::string described_by;       ///< "the virtual gyro", "recording FILE", … ("" nothing)
  std::optional<double> latitude_deg;
};

/// Throws SessionError(config): a profile that matches no gyro (field "profile"), two
/// profiles for one gyro, settings that do not work together.
std::vector<ResolvedGyro> resolve_gyros(const std::vector<GyroSlot>& slots, const std::string& card_serial,
                                        const SessionConfig& config,
                                        const std::vector<calib::LoadedProfile>& given,
                                        const std::vector<calib::LoadedProfile>& from_dir,
                                        std::vector<std::string>& notes);

/// The compensator configuration of a gyro under one compensator spec.
GyroCompensatorConfig compensator_config(const calib::GyroProfile& effective, const CompensatorSpec& spec);

}  // namespace rlgc::session::detail
