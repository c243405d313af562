dmu_unit_tests(geometry SOURCES test_geometry.cpp test_collision.cpp test_sightline_property.cpp
  LINK dmu::scenario)
