dmu_unit_tests(scenario SOURCES test_scenario.cpp test_ompl_import.cpp LINK dmu::scenario)

# OMPL plans a path for OMPL.app problems with a checker written as OMPL.app's; the import must
# judge it as OMPL.app does. Built when OMPL (Debian's libompl-dev) is there. Not through
# find_package(ompl): Debian's omplConfig.cmake names boost .so files that only the boost -dev
# packages install, which libompl.so itself does not need.
find_path(DMU_OMPL_INCLUDE_DIR ompl/geometric/planners/rrt/RRTConnect.h
  PATH_SUFFIXES ompl-1.6 ompl-1.5 ompl)
find_library(DMU_OMPL_LIBRARY NAMES ompl)
if(DMU_OMPL_INCLUDE_DIR AND DMU_OMPL_LIBRARY)
  add_executable(dmu_ompl_plan_tests test_ompl_plan.cpp)
  target_include_directories(dmu_ompl_plan_tests SYSTEM PRIVATE ${DMU_OMPL_INCLUDE_DIR})
  target_link_libraries(dmu_ompl_plan_tests PRIVATE dmu::scenario ${DMU_OMPL_LIBRARY}
    assimp::assimp fcl GTest::gtest_main dmu::warnings)
  target_compile_definitions(dmu_ompl_plan_tests PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}")
  gtest_discover_tests(dmu_ompl_plan_tests PROPERTIES LABELS unit TIMEOUT 240)
else()
  message(STATUS "OMPL not found (libompl-dev): the OMPL.app path planning test is not built")
endif()
