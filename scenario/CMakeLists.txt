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

# dmu::scenario: the scenario files' parser (agents' params checked through the kinds'
# registry), the built-in scenarios and the OMPL.app import (README.md).
dmu_library(scenario SOURCES ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario.cpp src/scenario.cpp
  src/ompl_import.cpp
  PUBLIC dmu::agents dmu::blackboard dmu::tasks dmu::protocol dmu::planning dmu::model yaml-cpp
  PRIVATE dmu::common assimp::assimp)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
