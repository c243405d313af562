# dmu::model: the scene model, kinematics from URDF, IK, orientation goals, an actor's collisions
# and clearance, the path judged between ticks (README.md).
dmu_library(model SOURCES src/model.cpp src/kinematics.cpp src/ik.cpp src/orientation.cpp
  src/scene_collision.cpp src/scene_clearance.cpp src/path_check.cpp
  PUBLIC dmu::geometry Eigen3::Eigen fcl Threads::Threads PRIVATE urdfdom::urdfdom_model)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
