# core/: the event model, decoding and theory. Depends on nothing of ours.
add_library(rlgc_core
  src/channel_map.cpp
  src/quadrature_decoder.cpp
  src/theory.cpp
  src/truth_stats.cpp
  src/analysis/allan.cpp
  src/analysis/session_summary.cpp
  src/compensator/compensator.cpp
  src/compensator/estimator.cpp
  src/compensator/gyro_compensator.cpp
  src/compensator/lockin_model.cpp
)
target_include_directories(rlgc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_core PUBLIC Eigen3::Eigen PRIVATE rlgc_warnings)
