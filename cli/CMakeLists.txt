# cli/: the `rlgc` command, composing core/ and daq/.
add_executable(rlgc
  allan_command.cpp
  bench_command.cpp
  bounded_source.cpp
  devices_command.cpp
  interrupt.cpp
  live_view.cpp
  source_spec.cpp
  paper_command.cpp
  gyro_options.cpp
  json_file.cpp
  compensated_run.cpp
  estimator_options.cpp
  gyro_metadata.cpp
  replay_commands.cpp
  session_report.cpp
  session_setup.cpp
  main.cpp
  simulate_command.cpp
  theory_command.cpp
)
target_link_libraries(rlgc PRIVATE rlgc_replay rlgc_daq rlgc_core rlgc_warnings fmt::fmt
  nlohmann_json::nlohmann_json CLI11::CLI11)
install(TARGETS rlgc RUNTIME DESTINATION bin)
