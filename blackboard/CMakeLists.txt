# dmu::blackboard: the arbiter (README.md).
dmu_library(blackboard SOURCES src/blackboard.cpp PUBLIC dmu::protocol dmu::model)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
