# dmu-launch (launcher/). Unit (label unit): the session file and its error messages, the
# commands it implies, the domain lease, the supervisor with fake processes and a fake clock.
add_executable(dmu_launch_unit_tests test_session.cpp test_supervisor.cpp)
target_link_libraries(dmu_launch_unit_tests PRIVATE dmu::launch GTest::gtest_main dmu::warnings)
gtest_discover_tests(dmu_launch_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# Integration (label integration): the real dmu-launch on generated session files, with real
# dmu-blackboard and dmu-agent processes, each test on a DDS domain of its own.
add_executable(dmu_launch_tests test_launch_processes.cpp)
target_link_libraries(dmu_launch_tests PRIVATE GTest::gtest_main dmu::warnings)
target_include_directories(dmu_launch_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dmu_launch_tests PRIVATE
  DMU_LAUNCH_EXE="$<TARGET_FILE:dmu-launch>"
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/tests/scenarios"
  DMU_NETNS_HOSTS="${PROJECT_SOURCE_DIR}/deploy/netns-hosts.sh")
add_dependencies(dmu_launch_tests dmu-launch dmu-blackboard dmu-agent)
gtest_discover_tests(dmu_launch_tests PROPERTIES LABELS integration TIMEOUT 180)
