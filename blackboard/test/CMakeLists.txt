dmu_unit_tests(blackboard SOURCES test_blackboard.cpp LINK dmu::blackboard)
