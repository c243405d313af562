dmu_unit_tests(control SOURCES test_control.cpp LINK dmu::control dmu::report dmu::session dmu::agents)
