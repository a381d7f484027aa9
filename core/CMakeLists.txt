# SPDX-License-Identifier: GPL-3.0-or-later
# core/: the event model, decoding, the compensator, analysis and theory. Depends on nothing
# of ours (Eigen only).
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/rlgc/core/version.hpp @ONLY)
add_library(rlgc_core
  src/channel_map.cpp
  src/quadrature_decoder.cpp
  src/theory.cpp
  src/truth_stats.cpp
  src/analysis/allan.cpp
  src/analysis/allan_stream.cpp
  src/analysis/phase_store.cpp
  src/analysis/running_figures.cpp
  src/analysis/session_summary.cpp
  src/compensator/compensator.cpp
  src/compensator/estimator.cpp
  src/compensator/fresnel.cpp
  src/compensator/gyro_compensator.cpp
  src/compensator/gyro_workers.cpp
  src/compensator/lockin_model.cpp
  src/compensator/step_corrector.cpp
  src/compensator/dither_meter.cpp
  src/compensator/carrier_moments.cpp
  src/compensator/dither_stripper.cpp
  src/compensator/pickoff_smoother.cpp
  src/compensator/level_pattern.cpp
)
target_include_directories(rlgc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(rlgc_core PUBLIC Eigen3::Eigen PRIVATE rlgc_warnings Threads::Threads)
# The edge fit's block sums add every product in a fixed order on every path (portable, AVX2):
# a fused multiply-add, which a build for a newer CPU could contract them into, would round
# them differently from one machine to the next.
set_source_files_properties(src/compensator/carrier_moments.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
