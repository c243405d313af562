include(GoogleTest)

add_executable(dmu_unit_tests
  unit/test_blackboard.cpp
  unit/test_scenario.cpp
  unit/test_agents.cpp
  unit/test_session.cpp
  unit/test_operator.cpp
  unit/test_control.cpp
  unit/test_geometry.cpp
  unit/test_collision.cpp
  unit/test_scene_clearance.cpp
  unit/test_clearance_paths.cpp
  unit/test_repulsion.cpp
  unit/test_kinematics.cpp
  unit/test_head.cpp
  unit/test_report.cpp
  unit/test_trap.cpp
  unit/test_ik.cpp
  unit/test_robot.cpp
  unit/test_bottle.cpp
  unit/test_visibility.cpp
  unit/test_sightline_property.cpp
  unit/test_display.cpp
  unit/test_agent_runtime.cpp
  unit/test_journal.cpp
  unit/test_path_check.cpp
  unit/test_orientation.cpp)
target_link_libraries(dmu_unit_tests PRIVATE dmu::core dmu::control GTest::gtest_main dmu::warnings)
target_include_directories(dmu_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
set(DMU_OMPL_DIR "${PROJECT_SOURCE_DIR}/../shared/bench/ompl" CACHE PATH "OMPL.app benchmark scenes")
target_compile_definitions(dmu_unit_tests PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}"
  DMU_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios"
  DMU_TEST_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
gtest_discover_tests(dmu_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# The DDS adapter's conversions (no participant is created: the IDL types only).
add_executable(dmu_convert_tests unit/test_convert.cpp)
target_link_libraries(dmu_convert_tests PRIVATE dmu::dds GTest::gtest_main dmu::warnings)
gtest_discover_tests(dmu_convert_tests PROPERTIES LABELS unit TIMEOUT 60)

# Integration: real dmu-blackboard and dmu-agent processes over Fast DDS, one domain per test.
add_executable(dmu_integration_tests integration/test_processes.cpp integration/test_ctl.cpp)
target_link_libraries(dmu_integration_tests PRIVATE dmu::core GTest::gtest_main dmu::warnings)
target_include_directories(dmu_integration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(dmu_integration_tests PRIVATE
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_CTL_EXE="$<TARGET_FILE:dmu-ctl>"
  DMU_TEST_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
add_dependencies(dmu_integration_tests dmu-blackboard dmu-agent dmu-ctl)
gtest_discover_tests(dmu_integration_tests PROPERTIES LABELS integration TIMEOUT 180)
add_subdirectory(operator)
add_subdirectory(viewer)
add_subdirectory(faults)
add_subdirectory(launcher)
