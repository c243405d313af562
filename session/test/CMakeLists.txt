dmu_unit_tests(session SOURCES test_session.cpp test_journal.cpp test_clearance_paths.cpp
  test_guide_session.cpp
  LINK dmu::session dmu::report dmu::agents)
