# SPDX-License-Identifier: GPL-3.0-or-later
# replay/: the crash-safe session recording, its reader, and replay as an event source.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
add_library(rlgc_replay
  src/chunk_codec.cpp
  src/recording_metadata.cpp
  src/recording_scan.cpp
  src/recording_reader.cpp
  src/recording_writer.cpp
  src/ptu_source.cpp
  src/replay_source.cpp
  src/edge_fit_file.cpp
)
target_include_directories(rlgc_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_replay PUBLIC rlgc_core nlohmann_json::nlohmann_json
  PRIVATE rlgc_warnings fmt::fmt PkgConfig::ZSTD PkgConfig::XXHASH Threads::Threads)
