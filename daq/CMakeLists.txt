# daq/: sources of timestamped crossing events. The virtual gyro + card is the default.
add_library(rlgc_daq
  src/virtual/comparator_bank.cpp
  src/virtual/dither.cpp
  src/virtual/gyro_params.cpp
  src/virtual/phase_segment.cpp
  src/virtual/virtual_card.cpp
  src/virtual/virtual_gyro.cpp
)
target_include_directories(rlgc_daq PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_daq PUBLIC rlgc_core PRIVATE rlgc_warnings fmt::fmt)
