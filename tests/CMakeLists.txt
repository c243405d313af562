include(GoogleTest)

# The unit tests live beside their libraries (<lib>/test); here: processes and whole sessions.
# Integration: real dmu-blackboard and dmu-agent processes over Fast DDS, one domain per test.
add_executable(dmu_integration_tests integration/test_processes.cpp integration/test_ctl.cpp
  integration/test_check.cpp)
target_link_libraries(dmu_integration_tests PRIVATE dmu::session GTest::gtest_main dmu::warnings)
target_include_directories(dmu_integration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(dmu_integration_tests PRIVATE
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_CTL_EXE="$<TARGET_FILE:dmu-ctl>"
  DMU_TEST_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
add_dependencies(dmu_integration_tests dmu-blackboard dmu-agent dmu-ctl)
gtest_discover_tests(dmu_integration_tests PROPERTIES LABELS integration TIMEOUT 300)
add_subdirectory(operator)
add_subdirectory(viewer)
add_subdirectory(faults)
add_subdirectory(launcher)
add_subdirectory(golden)

# The libraries depend one way (tests/architecture/check_layers.sh), and the check itself
# refuses a back edge.
add_test(NAME Architecture.LibrariesDependOneWay
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.sh ${PROJECT_SOURCE_DIR})
add_test(NAME Architecture.TheCheckRefusesBackEdges
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/test_check_layers.sh)
set_tests_properties(Architecture.LibrariesDependOneWay Architecture.TheCheckRefusesBackEdges
  PROPERTIES LABELS unit TIMEOUT 60)
