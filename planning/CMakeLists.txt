# dmu::planning: a global path for one actor, planned with OMPL on the project's own collision
# model (README.md). OMPL is required (Debian's libompl-dev). Found by hand rather than through
# find_package(ompl): Debian's omplConfig.cmake names boost .so files that only the boost -dev
# packages install, which libompl.so itself does not need (scenario/test does the same).
find_path(DMU_OMPL_INCLUDE_DIR ompl/geometric/planners/rrt/RRTConnect.h
  PATH_SUFFIXES ompl-1.6 ompl-1.5 ompl)
find_library(DMU_OMPL_LIBRARY NAMES ompl)
if(NOT DMU_OMPL_INCLUDE_DIR OR NOT DMU_OMPL_LIBRARY)
  message(FATAL_ERROR "OMPL not found: the planning library (the guide agent) needs it. On Debian: "
    "apt-get install libompl-dev (or set DMU_OMPL_INCLUDE_DIR and DMU_OMPL_LIBRARY)")
endif()

dmu_library(planning SOURCES src/planner.cpp src/space.cpp src/planners.cpp
  PUBLIC dmu::model PRIVATE ${DMU_OMPL_LIBRARY} Threads::Threads)
# OMPL's headers are not ours to keep free of warnings (-Wpedantic finds some in them).
target_include_directories(dmu_planning SYSTEM PRIVATE ${DMU_OMPL_INCLUDE_DIR})
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
