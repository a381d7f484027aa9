# SPDX-License-Identifier: GPL-3.0-or-later
# frontend/: what every front end shares above the session engine -- the session flags
# (CLI11) and how they fill a SessionConfig, so `rlgc` and `rlgc-gui` take the same flags.
add_library(rlgc_frontend src/bench_flags.cpp src/flags.cpp)
target_include_directories(rlgc_frontend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_frontend PUBLIC rlgc_session CLI11::CLI11 PRIVATE rlgc_warnings fmt::fmt)
