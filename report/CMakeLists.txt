# dmu::report: the task reports (CSV, JSON, HTML) and the comfort figures (README.md).
dmu_library(report SOURCES src/report.cpp src/summary.cpp PUBLIC dmu::session dmu::scenario dmu::tasks
  PRIVATE dmu::common)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
