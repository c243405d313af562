# Golden.<scenario>: the shipped lockstep scenarios against their reference trajectories
# (README.md). Real processes, a DDS domain per test (support/process.hpp).
add_executable(dmu_golden_tests test_golden.cpp)
target_link_libraries(dmu_golden_tests PRIVATE GTest::gtest dmu::warnings)
target_include_directories(dmu_golden_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_compile_definitions(dmu_golden_tests PRIVATE
  DMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_OPERATOR_EXE="$<TARGET_FILE:dmu-operator>")
add_dependencies(dmu_golden_tests dmu-blackboard dmu-agent dmu-operator)
# The tests are cases.txt's lines, listed when ctest runs (PRE_TEST): a line added is a test
# without a rebuild.
gtest_discover_tests(dmu_golden_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration
  TIMEOUT 180)
