# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(bench_virtual_gyro bench_virtual_gyro.cpp)
target_link_libraries(bench_virtual_gyro PRIVATE rlgc_daq rlgc_core rlgc_warnings benchmark::benchmark)
add_executable(bench_compensator bench_compensator.cpp)
target_link_libraries(bench_compensator PRIVATE rlgc_daq rlgc_core rlgc_warnings benchmark::benchmark)
add_executable(bench_recording bench_recording.cpp)
target_link_libraries(bench_recording PRIVATE rlgc_session rlgc_replay rlgc_daq rlgc_core rlgc_warnings benchmark::benchmark)
add_executable(bench_usb_decode bench_usb_decode.cpp)
target_link_libraries(bench_usb_decode PRIVATE rlgc_daq rlgc_core rlgc_warnings benchmark::benchmark)
