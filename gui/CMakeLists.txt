# SPDX-License-Identifier: GPL-3.0-or-later
# gui/: the Qt front end. plot/ (rlgc_plot) holds what the window and the report renderer
# share: the decimating pyramid and the live model (plain C++), and the plots (QCustomPlot).
# app/ is rlgc-gui, one more observer of a session.
set(CMAKE_AUTOMOC ON)
find_package(Qt5 REQUIRED COMPONENTS Widgets PrintSupport)
find_package(QCustomPlot REQUIRED)

add_library(rlgc_plot_model plot/src/series_pyramid.cpp plot/src/live_model.cpp)
target_include_directories(rlgc_plot_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plot/include)
target_link_libraries(rlgc_plot_model PUBLIC rlgc_session PRIVATE rlgc_warnings)

add_library(rlgc_plot plot/src/plots.cpp)
target_link_libraries(rlgc_plot PUBLIC rlgc_plot_model Qt5::Widgets Qt5::PrintSupport QCustomPlot::QCustomPlot
  PRIVATE rlgc_warnings)

add_library(rlgc_gui_window app/main_window.cpp app/session_runner.cpp app/turnaround_table_view.cpp)
target_include_directories(rlgc_gui_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app)
target_link_libraries(rlgc_gui_window PUBLIC rlgc_plot rlgc_session PRIVATE rlgc_warnings)

add_executable(rlgc-gui app/main.cpp)
target_link_libraries(rlgc-gui PRIVATE rlgc_gui_window rlgc_frontend nlohmann_json::nlohmann_json rlgc_warnings)
install(TARGETS rlgc-gui RUNTIME DESTINATION bin)
