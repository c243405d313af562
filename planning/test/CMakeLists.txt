# Scenes built in code or parsed from small scenario texts (dmu::scenario, for the fixtures);
# the OMPL.app scenes for the narrow-passage test.
dmu_unit_tests(planning SOURCES test_planner.cpp LINK dmu::planning dmu::scenario)
