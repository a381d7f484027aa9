# SPDX-License-Identifier: GPL-3.0-or-later
# The test suite, one folder per module. Each test links only what it tests (and what makes
# its input): the core tests link rlgc_core alone, which shows core stands alone.
include(GoogleTest)
# tests/support/: helpers the test programs share (header-only).
include_directories(${CMAKE_CURRENT_SOURCE_DIR})

function(rlgc_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LINK} rlgc_warnings GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# core/: nothing of ours but core.
rlgc_test(test_theory SOURCES core/test_theory.cpp LINK rlgc_core)
rlgc_test(test_quadrature_decoder SOURCES core/test_quadrature_decoder.cpp LINK rlgc_core)
rlgc_test(test_chatter_filter SOURCES core/test_chatter_filter.cpp LINK rlgc_core)
rlgc_test(test_pickoff_smoother SOURCES core/test_pickoff_smoother.cpp LINK rlgc_core)
rlgc_test(test_level_pattern SOURCES core/test_level_pattern.cpp LINK rlgc_core)
rlgc_test(test_carrier_moments SOURCES core/test_carrier_moments.cpp LINK rlgc_core)
rlgc_test(test_dither_stripper_crossings SOURCES core/test_dither_stripper_crossings.cpp LINK rlgc_core)
rlgc_test(test_dither_stripper_centre SOURCES core/test_dither_stripper_centre.cpp LINK rlgc_core)
rlgc_test(test_dither_stripper_segments SOURCES core/test_dither_stripper_segments.cpp LINK rlgc_core)
rlgc_test(test_carrier_moments_kernel SOURCES core/test_carrier_moments_kernel.cpp LINK rlgc_core)
rlgc_test(test_fixed_cholesky SOURCES core/test_fixed_cholesky.cpp LINK rlgc_core)
rlgc_test(test_estimators SOURCES core/test_estimators.cpp LINK rlgc_core)
rlgc_test(test_allan SOURCES core/test_allan.cpp LINK rlgc_core)
rlgc_test(test_allan_stream SOURCES core/test_allan_stream.cpp LINK rlgc_core)
rlgc_test(test_angle_phase SOURCES core/test_angle_phase.cpp LINK rlgc_core)
target_compile_definitions(test_allan_stream PRIVATE RLGC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# calib/
rlgc_test(test_gyro_profile SOURCES calib/test_gyro_profile.cpp LINK rlgc_calib)
rlgc_test(test_selection SOURCES calib/test_selection.cpp LINK rlgc_calib)

# daq/
rlgc_test(test_virtual_gyro SOURCES daq/test_virtual_gyro.cpp daq/test_comparator_bank.cpp daq/test_phase_segment.cpp daq/test_angle_series.cpp LINK rlgc_daq)
rlgc_test(test_virtual_card SOURCES daq/test_virtual_card.cpp LINK rlgc_daq)
rlgc_test(test_packet_decoder SOURCES daq/test_packet_decoder.cpp LINK rlgc_daq)
rlgc_test(test_read_ahead_source SOURCES daq/test_read_ahead_source.cpp LINK rlgc_daq)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_LIBZIP REQUIRED IMPORTED_TARGET libzip)
rlgc_test(test_sigrok SOURCES daq/test_sigrok.cpp LINK rlgc_daq PkgConfig::TEST_LIBZIP)
target_compile_definitions(test_sigrok PRIVATE RLGC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# replay/ (the virtual card makes the recordings it reads)
rlgc_test(test_recording SOURCES replay/test_recording.cpp LINK rlgc_replay rlgc_daq)
rlgc_test(test_edge_fit_file SOURCES replay/test_edge_fit_file.cpp LINK rlgc_replay)
rlgc_test(test_ptu SOURCES replay/test_ptu.cpp LINK rlgc_replay rlgc_daq nlohmann_json::nlohmann_json)
target_compile_definitions(test_ptu PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>" RLGC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_ptu rlgc)

# session/
rlgc_test(test_sigrok_session SOURCES session/test_sigrok_session.cpp LINK nlohmann_json::nlohmann_json)
target_compile_definitions(test_sigrok_session PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>" RLGC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_sigrok_session rlgc)
rlgc_test(test_compensator SOURCES session/test_compensator.cpp LINK rlgc_session rlgc_daq)
rlgc_test(test_edge_fit_cache SOURCES session/test_edge_fit_cache.cpp LINK rlgc_session)
rlgc_test(test_edge_angle SOURCES session/test_edge_angle.cpp LINK rlgc_session rlgc_daq)
rlgc_test(test_session SOURCES session/test_session.cpp LINK rlgc_session rlgc_daq rlgc_replay)
# One process for the whole calibration suite: its tests share one 110 s recording and its
# calibration, which would otherwise be made again for every test.
add_executable(test_calibration session/test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE rlgc_session rlgc_warnings GTest::gtest_main)
add_test(NAME Calibration.Suite COMMAND test_calibration)
set_tests_properties(Calibration.Suite PROPERTIES COST 500 TIMEOUT 600)

# gui/: the plot model (plain C++), the window (Qt Test, offscreen), and rlgc-gui end to end.
find_package(Qt5 REQUIRED COMPONENTS Gui Widgets Test)
rlgc_test(test_series_pyramid SOURCES gui/test_series_pyramid.cpp LINK rlgc_plot_model)
rlgc_test(test_gui_offscreen SOURCES gui/test_gui_offscreen.cpp LINK Qt5::Gui nlohmann_json::nlohmann_json)
target_compile_definitions(test_gui_offscreen PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>" RLGC_GUI_BINARY="$<TARGET_FILE:rlgc-gui>")
add_dependencies(test_gui_offscreen rlgc rlgc-gui)
# The window under Qt Test: its own main, which makes the offscreen QApplication first.
add_executable(test_gui gui/test_gui.cpp)
target_link_libraries(test_gui PRIVATE rlgc_gui_window Qt5::Test rlgc_warnings GTest::gtest nlohmann_json::nlohmann_json)
target_compile_definitions(test_gui PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_gui rlgc)
gtest_discover_tests(test_gui DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# cli/: the rlgc command as a user meets it
rlgc_test(test_cli SOURCES cli/test_cli.cpp LINK nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>" RLGC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_cli rlgc)
rlgc_test(test_golden_figures SOURCES cli/test_golden_figures.cpp LINK nlohmann_json::nlohmann_json)
target_compile_definitions(test_golden_figures PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>"
  RLGC_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/golden")
add_dependencies(test_golden_figures rlgc)

# validation/: rlgc against the independent simulator's files and truth
rlgc_test(test_independent_sim SOURCES validation/test_independent_sim.cpp LINK nlohmann_json::nlohmann_json)
target_compile_definitions(test_independent_sim PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>"
  RLGC_INDEPENDENT_SIM="$<TARGET_FILE:rlgc-independent-sim>")
add_dependencies(test_independent_sim rlgc rlgc-independent-sim)

# usb/: the USB backend against an emulated card -- the real libusb code under umockdev. As
# libusb's own umockdev test does, the binary links libumockdev-preload ahead of libc (so it
# interposes open/ioctl for libusb too) rather than running under umockdev-wrapper's
# LD_PRELOAD: that keeps the ASan runtime first in sanitizer builds and needs no wrapper for
# test discovery.
find_package(PkgConfig REQUIRED)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
add_library(rlgc_usb_emulator STATIC usb/emulated_card.cpp)
target_include_directories(rlgc_usb_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rlgc_usb_emulator PUBLIC rlgc_daq PkgConfig::UMOCKDEV PRIVATE rlgc_warnings fmt::fmt)
add_executable(test_usb usb/test_usb.cpp)
target_link_libraries(test_usb PRIVATE -Wl,--no-as-needed umockdev-preload -Wl,--as-needed
  rlgc_usb_emulator rlgc_replay rlgc_daq rlgc_core rlgc_warnings GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_usb PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_usb rlgc)
gtest_discover_tests(test_usb DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Soak*" PROPERTIES TIMEOUT 180)
# The 60 s soak on its own, scheduled first so the rest of the suite runs beside it.
add_test(NAME UsbTest.SoakOneMinuteThreeGyrosNoLoss COMMAND test_usb --gtest_filter=UsbTest.SoakOneMinuteThreeGyrosNoLoss)
set_tests_properties(UsbTest.SoakOneMinuteThreeGyrosNoLoss PROPERTIES COST 1000 TIMEOUT 300)
# The window against the emulated card: unplugged mid-session (same preload as test_usb).
add_executable(test_gui_usb gui/test_gui_usb.cpp)
target_link_libraries(test_gui_usb PRIVATE -Wl,--no-as-needed umockdev-preload -Wl,--as-needed
  rlgc_usb_emulator rlgc_gui_window rlgc_replay Qt5::Test rlgc_warnings GTest::gtest)
gtest_discover_tests(test_gui_usb DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# setup/: the house -- every package the build uses is one scripts/setup-deps.sh installs,
# and no folder includes one it may not (docs/architecture.md).
add_test(NAME Setup.EveryPackageTheBuildUsesIsInstalledBySetupDeps
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/setup/check_deps.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/scripts/setup-deps.sh)
add_test(NAME Setup.TheDependencyCheckNamesAPackageLeftOut
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/setup/check_deps_catches.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/scripts/setup-deps.sh)
add_test(NAME Setup.EveryFolderIncludesOnlyWhatItMay
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/setup/check_layers.sh ${PROJECT_SOURCE_DIR})
