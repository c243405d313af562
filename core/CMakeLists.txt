# The built-in scenario is the file scenarios/planar-mobile.yaml, compiled in.
set(builtin_yaml ${PROJECT_SOURCE_DIR}/scenarios/planar-mobile.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${builtin_yaml})
file(READ ${builtin_yaml} DMU_BUILTIN_SCENARIO)
configure_file(src/builtin_scenario.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario.cpp @ONLY)

add_library(dmu_core STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario.cpp
  src/model.cpp
  src/blackboard.cpp
  src/scenario.cpp
  src/agents.cpp
  src/agent_runtime.cpp
  src/session.cpp
  src/inprocess_bus.cpp
  src/geometry.cpp
  src/collision.cpp
  src/scene_collision.cpp
  src/ompl_import.cpp
  src/kinematics.cpp
  src/visibility.cpp)
add_library(dmu::core ALIAS dmu_core)
target_include_directories(dmu_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_core PUBLIC yaml-cpp Eigen3::Eigen fcl Threads::Threads
  PRIVATE assimp::assimp urdfdom::urdfdom_model dmu::warnings)
