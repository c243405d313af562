include(GoogleTest)

add_executable(dmu_unit_tests
  unit/test_blackboard.cpp
  unit/test_scenario.cpp
  unit/test_agents.cpp
  unit/test_agent_kinds.cpp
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
  unit/test_orientation.cpp
  unit/test_ompl_import.cpp)
target_link_libraries(dmu_unit_tests PRIVATE dmu::agent_kinds dmu::core dmu::control
  nlohmann_json::nlohmann_json GTest::gtest_main dmu::warnings)
target_include_directories(dmu_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
set(DMU_OMPL_DIR "${PROJECT_SOURCE_DIR}/../shared/bench/ompl" CACHE PATH "OMPL.app benchmark scenes")
target_compile_definitions(dmu_unit_tests PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}"
  DMU_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios"
  DMU_TEST_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
gtest_discover_tests(dmu_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# OMPL plans a path for OMPL.app problems with a checker written as OMPL.app's; the import must
# judge it as OMPL.app does. Built when OMPL (Debian's libompl-dev) is there. Not through
# find_package(ompl): Debian's omplConfig.cmake names boost .so files that only the boost -dev
# packages install, which libompl.so itself does not need.
find_path(DMU_OMPL_INCLUDE_DIR ompl/geometric/planners/rrt/RRTConnect.h
  PATH_SUFFIXES ompl-1.6 ompl-1.5 ompl)
find_library(DMU_OMPL_LIBRARY NAMES ompl)
if(DMU_OMPL_INCLUDE_DIR AND DMU_OMPL_LIBRARY)
  add_executable(dmu_ompl_plan_tests unit/test_ompl_plan.cpp)
  target_include_directories(dmu_ompl_plan_tests SYSTEM PRIVATE ${DMU_OMPL_INCLUDE_DIR})
  target_link_libraries(dmu_ompl_plan_tests PRIVATE dmu::core ${DMU_OMPL_LIBRARY} assimp::assimp
    fcl GTest::gtest_main dmu::warnings)
  target_compile_definitions(dmu_ompl_plan_tests PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}")
  gtest_discover_tests(dmu_ompl_plan_tests PROPERTIES LABELS unit TIMEOUT 240)
else()
  message(STATUS "OMPL not found (libompl-dev): the OMPL.app path planning test is not built")
endif()

# The DDS adapter's conversions (no participant is created: the IDL types only).
add_executable(dmu_convert_tests unit/test_convert.cpp)
target_link_libraries(dmu_convert_tests PRIVATE dmu::dds GTest::gtest_main dmu::warnings)
gtest_discover_tests(dmu_convert_tests PROPERTIES LABELS unit TIMEOUT 60)

# Integration: real dmu-blackboard and dmu-agent processes over Fast DDS, one domain per test.
add_executable(dmu_integration_tests integration/test_processes.cpp integration/test_ctl.cpp
  integration/test_check.cpp)
target_link_libraries(dmu_integration_tests PRIVATE dmu::core GTest::gtest_main dmu::warnings)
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
