# dmu-verify's tests: its own kinematics, ray casting and collision along the path against
# hand-made results folders, the dmu-verify program's exit codes, and honest sessions (in
# process, and as real dmu-blackboard and dmu-agent processes) that must verify.
include(GoogleTest)

add_executable(dmu_verify_tests test_frames.cpp test_raycast.cpp test_path.cpp test_view.cpp
  test_program.cpp test_sessions.cpp)
target_link_libraries(dmu_verify_tests PRIVATE dmu::verify dmu::report dmu::common fcl GTest::gtest_main
  dmu::warnings)
# White-box: the library's own headers (scene.hpp) and the tests' support (in-process runs).
target_include_directories(dmu_verify_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src
  ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dmu_verify_tests PRIVATE
  DMU_VERIFY_EXE="$<TARGET_FILE:dmu-verify>"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
add_dependencies(dmu_verify_tests dmu-verify)
gtest_discover_tests(dmu_verify_tests PROPERTIES LABELS unit TIMEOUT 120)

# A real session, end to end: dmu-blackboard re-checks it and says so (exit code 7 on a
# disagreement).
add_executable(dmu_verify_integration_tests test_blackboard.cpp)
target_link_libraries(dmu_verify_integration_tests PRIVATE dmu::verify dmu::report GTest::gtest_main
  dmu::warnings)
target_include_directories(dmu_verify_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dmu_verify_integration_tests PRIVATE
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
add_dependencies(dmu_verify_integration_tests dmu-blackboard dmu-agent)
gtest_discover_tests(dmu_verify_integration_tests PROPERTIES LABELS integration
  TIMEOUT 180)
