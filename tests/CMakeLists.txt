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

rlgc_test(test_recording test_recording.cpp)
target_link_libraries(test_recording PRIVATE rlgc_replay)

rlgc_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE RLGC_BINARY="$<TARGET_FILE:rlgc>")
add_dependencies(test_cli rlgc)
