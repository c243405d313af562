dmu_unit_tests(tasks SOURCES test_tasks.cpp test_visibility.cpp test_trap.cpp test_robot.cpp test_bottle.cpp
  LINK dmu::report dmu::session dmu::scenario dmu::agents)
