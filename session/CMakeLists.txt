# dmu::session: the session loop, its controls, the trajectory writer and the journal (README.md).
dmu_library(session SOURCES src/session.cpp src/journal.cpp src/trajectory_csv.cpp
  PUBLIC dmu::scenario dmu::blackboard dmu::tasks dmu::protocol dmu::model
  PRIVATE dmu::common SQLite::SQLite3)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
