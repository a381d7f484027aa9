# SPDX-License-Identifier: GPL-3.0-or-later
# cli/: the `rlgc` command. It parses flags into session configs, renders what sessions
# report, and maps errors to exit codes; the work is the session library's.
add_executable(rlgc
  allan_command.cpp
  bench_command.cpp
  calibrate_command.cpp
  devices_command.cpp
  json_file.cpp
  live_view.cpp
  main.cpp
  paper_command.cpp
  render.cpp
  replay_commands.cpp
  simulate_command.cpp
  stop_signal.cpp
  theory_command.cpp
  turnarounds_command.cpp
)
target_link_libraries(rlgc PRIVATE rlgc_frontend rlgc_session rlgc_warnings fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11
  Threads::Threads)
install(TARGETS rlgc RUNTIME DESTINATION bin)
