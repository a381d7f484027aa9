# SPDX-License-Identifier: GPL-3.0-or-later
# session/: the engine every front end runs -- a source from the one factory, each gyro's
# profile resolved, compensators on the stream, the recorder and other sinks, the summary.
# daq/ and replay/ are private: front ends see sessions, never drivers or file formats.
add_library(rlgc_session
  src/calibration_run.cpp
  src/csv_export.cpp
  src/event_export.cpp
  src/devices.cpp
  src/edge_fit_cache.cpp
  src/figures.cpp
  src/gyro_setup.cpp
  src/paper_study.cpp
  src/recorder.cpp
  src/recording_info.cpp
  src/result_collector.cpp
  src/result_store.cpp
  src/session.cpp
  src/session_summary.cpp
  src/source_factory.cpp
  src/source_spec.cpp
  src/turnaround_table.cpp
)
target_include_directories(rlgc_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rlgc_session
  PUBLIC rlgc_core rlgc_calib rlgc_sim_config nlohmann_json::nlohmann_json
  PRIVATE rlgc_daq rlgc_replay rlgc_warnings fmt::fmt Threads::Threads)
