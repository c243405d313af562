# dmu::tasks: what a task asks, how its success is judged and what is recorded of it (README.md).
dmu_library(tasks SOURCES src/visibility_check.cpp src/goal_reaching.cpp src/target_visibility.cpp
  PUBLIC dmu::protocol dmu::model dmu::geometry)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
