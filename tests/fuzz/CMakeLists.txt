# SPDX-License-Identifier: GPL-3.0-or-later
# libFuzzer targets (clang only: configure with CMAKE_CXX_COMPILER=clang++ -DRLGC_FUZZ=ON;
# scripts/fuzz.sh does it). Corpora live in corpus/ and are committed.
foreach(target fuzz_recording_reader fuzz_ptu fuzz_packet_decoder fuzz_sr_metadata fuzz_edge_fit_file)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE rlgc_replay rlgc_daq)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
