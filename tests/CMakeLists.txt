include(GoogleTest)

function(rlgc_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rlgc_daq rlgc_core rlgc_warnings GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

rlgc_test(test_theory test_theory.cpp)
rlgc_test(test_quadrature_decoder test_quadrature_decoder.cpp)
rlgc_test(test_virtual_gyro test_virtual_gyro.cpp)
rlgc_test(test_virtual_card test_virtual_card.cpp)
rlgc_test(test_estimators test_estimators.cpp)
rlgc_test(test_allan test_allan.cpp)
rlgc_test(test_compensator test_compensator.cpp)
rlgc_test(test_packet_decoder test_packet_decoder.cpp)

rlgc_test(test_recording test_recording.cpp)
target_link_libraries(test_recording PRIVATE rlgc_replay)
rlgc_test(test_ptu test_ptu.cpp)
target_link_libraries(test_ptu PRIVATE rlgc_replay nlohmann_json::nlohmann_json)
target_compile_definitions(test_ptu PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_ptu rlgc)

rlgc_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_cli rlgc)

# The USB backend against an emulated card: the real libusb code under umockdev. As libusb's
# own umockdev test does, the binary links libumockdev-preload ahead of libc (so it interposes
# open/ioctl for libusb too) rather than running under umockdev-wrapper's LD_PRELOAD: that
# keeps the ASan runtime first in sanitizer builds and needs no wrapper for test discovery.
find_package(PkgConfig REQUIRED)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
add_library(rlgc_usb_emulator STATIC usb/emulated_card.cpp)
target_include_directories(rlgc_usb_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rlgc_usb_emulator PUBLIC rlgc_daq PkgConfig::UMOCKDEV PRIVATE rlgc_warnings fmt::fmt)
add_executable(test_usb test_usb.cpp)
target_link_libraries(test_usb PRIVATE -Wl,--no-as-needed umockdev-preload -Wl,--as-needed
  rlgc_usb_emulator rlgc_replay rlgc_daq rlgc_core rlgc_warnings GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_usb PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_usb rlgc)
gtest_discover_tests(test_usb DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Soak*" PROPERTIES TIMEOUT 180)
# The 60 s soak on its own, scheduled first so the rest of the suite runs beside it.
add_test(NAME UsbTest.SoakOneMinuteThreeGyrosNoLoss COMMAND test_usb --gtest_filter=UsbTest.SoakOneMinuteThreeGyrosNoLoss)
set_tests_properties(UsbTest.SoakOneMinuteThreeGyrosNoLoss PROPERTIES COST 1000 TIMEOUT 300)
