# SPDX-License-Identifier: GPL-3.0-or-later
# daq/: sources of timestamped crossing events -- the virtual gyro + card (the default) and
# the USB counter card (libusb) -- and the wall-clock pacing a live session puts on them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
# libsigrok's C++ bindings (their pkg-config file also needs glibmm) and libzip, which reads
# a session file's directory and metadata before libsigrok opens it.
pkg_check_modules(SIGROKCXX REQUIRED IMPORTED_TARGET libsigrokcxx)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# GSL's inverse normal CDF: the virtual detector draws a uniform deviate per noise cell and
# turns it into noise only where the noise could switch a comparator.
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
find_path(READERWRITERQUEUE_INCLUDE_DIR readerwriterqueue/readerwritercircularbuffer.h REQUIRED)

# What a virtual gyro and card *are* (plain parameters, their checks and their JSON), apart
# from the simulator that runs them: a session is described with these without linking the
# simulator or libusb.
add_library(rlgc_sim_config
  src/virtual/gyro_params.cpp
  src/virtual/virtual_card_config.cpp
  src/virtual/sim_params_json.cpp
)
target_include_directories(rlgc_sim_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_sim_config PUBLIC rlgc_core nlohmann_json::nlohmann_json PRIVATE rlgc_warnings fmt::fmt)

add_library(rlgc_daq
  src/paced_source.cpp
  src/read_ahead_source.cpp
  src/virtual/comparator_bank.cpp
  src/virtual/dither.cpp
  src/virtual/drift_walk.cpp
  src/virtual/phase_segment.cpp
  src/virtual/virtual_card.cpp
  src/virtual/virtual_gyro.cpp
  src/usb/wire_protocol.cpp
  src/usb/packet_decoder.cpp
  src/usb/libusb_handles.cpp
  src/usb/usb_card.cpp
  src/usb/card_listing.cpp
  src/sigrok/logic_edges.cpp
  src/sigrok/logic_map.cpp
  src/sigrok/sr_metadata.cpp
  src/sigrok/sr_file.cpp
  src/sigrok/sigrok_source.cpp
  src/sigrok/sr_writer.cpp
)
target_include_directories(rlgc_daq PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(rlgc_daq SYSTEM PRIVATE ${READERWRITERQUEUE_INCLUDE_DIR})
target_link_libraries(rlgc_daq PUBLIC rlgc_core rlgc_sim_config
  PRIVATE rlgc_warnings fmt::fmt PkgConfig::LIBUSB PkgConfig::SIGROKCXX PkgConfig::LIBZIP PkgConfig::GSL Threads::Threads)
