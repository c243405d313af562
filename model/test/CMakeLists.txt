dmu_unit_tests(model SOURCES test_kinematics.cpp test_ik.cpp test_orientation.cpp
  test_scene_clearance.cpp test_path_check.cpp LINK dmu::report dmu::session dmu::scenario dmu::control)
