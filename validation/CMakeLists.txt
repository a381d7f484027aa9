# SPDX-License-Identifier: GPL-3.0-or-later
# validation/: a second gyro simulator, independent of rlgc (it links and includes nothing of
# ours: tests/setup/check_layers.sh holds it to that), whose PTU files and truth check the
# whole pipeline against physics rlgc did not write (docs/independent-simulator.md).
add_executable(rlgc-independent-sim independent_gyro_sim.cpp)
target_link_libraries(rlgc-independent-sim PRIVATE rlgc_warnings)
