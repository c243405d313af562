# dmu_library(NAME SOURCES src... [PUBLIC deps...] [PRIVATE deps...]): the static library
# dmu_NAME with its alias dmu::NAME, its headers in include/dmu/NAME/, the project's warnings.
function(dmu_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(dmu_${name} STATIC ${ARG_SOURCES})
  add_library(dmu::${name} ALIAS dmu_${name})
  target_include_directories(dmu_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(dmu_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE} dmu::warnings)
endfunction()

# dmu_unit_tests(NAME SOURCES test... [LINK deps...] [TIMEOUT s]): the GoogleTest binary
# dmu_NAME_tests beside a library, its tests labelled `unit`. Tests may build their fixtures
# with libraries above the one they test (a scenario parsed to get a scene); the layering
# check (tests/architecture) applies to the libraries' own code.
function(dmu_unit_tests name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LINK" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 60)
  endif()
  add_executable(dmu_${name}_tests ${ARG_SOURCES})
  target_link_libraries(dmu_${name}_tests PRIVATE ${ARG_LINK} GTest::gtest_main dmu::warnings)
  target_include_directories(dmu_${name}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(dmu_${name}_tests PRIVATE DMU_OMPL_DIR="${DMU_OMPL_DIR}"
    DMU_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios"
    DMU_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/tests/scenarios")
  gtest_discover_tests(dmu_${name}_tests PROPERTIES LABELS unit TIMEOUT ${ARG_TIMEOUT})
endfunction()
