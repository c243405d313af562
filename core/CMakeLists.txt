# The built-in scenarios are files of scenarios/, compiled in with the files they name, so that
# the main job runs from any directory: the default one (trap-visibility) and planar-mobile.
set(builtin_scenarios trap-visibility planar-mobile)
set(builtin_files ../models/manikin/manikin.urdf)  # as the scenarios name them
set(DMU_BUILTIN_SCENARIOS "")
foreach(name IN LISTS builtin_scenarios)
  set(file ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  file(READ ${file} text)
  string(APPEND DMU_BUILTIN_SCENARIOS "    {\"${name}\", R\"dmu_file(${text})dmu_file\"},\n")
endforeach()
set(DMU_BUILTIN_FILES "")
foreach(name IN LISTS builtin_files)
  set(file ${PROJECT_SOURCE_DIR}/scenarios/${name})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  file(READ ${file} text)
  string(APPEND DMU_BUILTIN_FILES "    {\"${name}\", R\"dmu_file(${text})dmu_file\"},\n")
endforeach()
configure_file(src/builtin_scenario.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario.cpp @ONLY)

add_library(dmu_core STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario.cpp
  src/model.cpp
  src/orientation.cpp
  src/blackboard.cpp
  src/scenario.cpp
  src/agent_runtime.cpp
  src/session.cpp
  src/inprocess_bus.cpp
  src/geometry.cpp
  src/collision.cpp
  src/scene_collision.cpp
  src/path_check.cpp
  src/scene_clearance.cpp
  src/ompl_import.cpp
  src/kinematics.cpp
  src/report.cpp
  src/visibility.cpp
  src/ik.cpp
  src/operator.cpp
  src/operator_input.cpp
  src/journal.cpp
  src/trajectory_csv.cpp)
add_library(dmu::core ALIAS dmu_core)
target_include_directories(dmu_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The scenario parser checks agents' params through the kinds' registry (agents/), and the agent
# runtime builds algorithms through it: a cycle until core is split (issue 15 item 1).
target_link_libraries(dmu_core PUBLIC yaml-cpp Eigen3::Eigen fcl Threads::Threads dmu_agent_kinds
  PRIVATE dmu::common assimp::assimp urdfdom::urdfdom_model SQLite::SQLite3 dmu::warnings)
