cmake_minimum_required(VERSION 3.25)
project(dmu_agents VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DMU_WERROR "Treat warnings as errors (CI)" OFF)
option(DMU_BUILD_TESTS "Build the test suite" ON)
option(DMU_BUILD_BENCH "Build the benchmarks" ON)

# Warnings for the project's own targets only; generated fastddsgen code gets none.
add_library(dmu_warnings INTERFACE)
target_compile_options(dmu_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${DMU_WERROR}>:-Werror>
  # GCC 12 reports -Wrestrict inside std::string's operator+ at -O3 (GCC bug 105651, false
  # positive); it is not a finding about this code.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
add_library(dmu::warnings ALIAS dmu_warnings)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DmuIdl)

find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Boost 1.74 REQUIRED CONFIG)    # Beast and Asio for the viewer, header-only
find_package(nlohmann_json 3.10 REQUIRED)  # the viewer's messages
find_package(SQLite3 REQUIRED)             # the session journal (session/src/journal.cpp)

include(DmuLibrary)

if(DMU_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
# The OMPL.app benchmark scenes (tests and bench/planning).
set(DMU_OMPL_DIR "${PROJECT_SOURCE_DIR}/../shared/bench/ompl" CACHE PATH "OMPL.app benchmark scenes")

# The libraries, lowest first: each may use only those above it in this list
# (docs/architecture.md, the library map; tests/architecture checks it).
add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(model)
add_subdirectory(planning)
add_subdirectory(protocol)
add_subdirectory(blackboard)
add_subdirectory(agents)
add_subdirectory(tasks)
add_subdirectory(scenario)
add_subdirectory(session)
add_subdirectory(report)
# The DDS adapter, the control client and the programs around them.
add_subdirectory(idl)
add_subdirectory(verify)
add_subdirectory(dds)
add_subdirectory(blackboard_server)
add_subdirectory(operator_bridge)
add_subdirectory(control)
add_subdirectory(viewer)
add_subdirectory(launcher)

if(DMU_BUILD_TESTS)
  add_subdirectory(common/test)
  add_subdirectory(control/test)
  add_subdirectory(dds/test)
  add_subdirectory(docs/examples/hold)
  add_subdirectory(tests)
  add_subdirectory(verify/test)
endif()
if(DMU_BUILD_BENCH)
  add_subdirectory(bench)
endif()
