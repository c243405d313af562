# dmu::agents: the agent algorithms' interface, the loop every agent process shares, the kinds'
# registry and one file pair per kind, the operator agent and its input (README.md).
dmu_library(agents SOURCES
  src/agent_runtime.cpp
  src/operator.cpp
  src/operator_input.cpp
  src/registry.cpp
  src/params.cpp
  src/kinds.cpp
  src/attraction.cpp
  src/constant.cpp
  src/guide.cpp
  src/head.cpp
  src/ik.cpp
  src/operator_kind.cpp
  src/repulsion.cpp
  src/visibility.cpp
  PUBLIC dmu::protocol dmu::planning dmu::model dmu::geometry yaml-cpp Eigen3::Eigen PRIVATE dmu::common)
# The schemas are designated initialisers that leave the other fields at their defaults; GCC
# before 13 warns about the fields left out (GCC bug 96868), which is the point here.
target_compile_options(dmu_agents PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-missing-field-initializers>)

add_executable(dmu-agent main.cpp)
target_link_libraries(dmu-agent PRIVATE dmu::agents dmu::common dmu::dds CLI11::CLI11
  dmu::warnings)
install(TARGETS dmu-agent)
if(DMU_BUILD_TESTS)
  add_subdirectory(test)
endif()
