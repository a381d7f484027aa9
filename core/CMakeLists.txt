# core/: the event model, decoding and theory. Depends on nothing of ours.
add_library(rlgc_core
  src/channel_map.cpp
  src/quadrature_decoder.cpp
  src/theory.cpp
  src/truth_stats.cpp
)
target_include_directories(rlgc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_core PRIVATE rlgc_warnings)
