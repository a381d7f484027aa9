# SPDX-License-Identifier: GPL-3.0-or-later
# calib/: gyro profiles (human-editable TOML, per serial) and, later, the calibration that
# fills them. Depends on core only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
add_library(rlgc_calib
  src/calibration.cpp
  src/gyro_profile.cpp
  src/profile_toml.cpp
  src/sweep.cpp
  src/turnaround_cache.cpp
)
target_include_directories(rlgc_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_calib PUBLIC rlgc_core PRIVATE rlgc_warnings fmt::fmt PkgConfig::TOMLPLUSPLUS PkgConfig::XXHASH Threads::Threads)
