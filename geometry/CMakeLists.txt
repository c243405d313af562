# dmu::geometry: meshes, the collision criterion, the view cone and its ray/segment tests (README.md).
dmu_library(geometry SOURCES src/geometry.cpp src/collision.cpp src/view_cone.cpp
  PUBLIC Eigen3::Eigen fcl PRIVATE assimp::assimp)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
