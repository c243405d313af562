# The agent kinds, one file pair each, and their registry (kinds.cpp lists them). The agent
# runtime and the scenario parser still live in core/ and call into the registry, so core and
# this library depend on each other until core is split (issue 15 item 1); CMake links cyclic
# static libraries by repeating them.
add_library(dmu_agent_kinds STATIC
  src/registry.cpp
  src/params.cpp
  src/kinds.cpp
  src/attraction.cpp
  src/constant.cpp
  src/head.cpp
  src/ik.cpp
  src/operator_kind.cpp
  src/repulsion.cpp
  src/visibility.cpp)
add_library(dmu::agent_kinds ALIAS dmu_agent_kinds)
# The schemas are designated initialisers that leave the other fields at their defaults; GCC
# before 13 warns about the fields left out (GCC bug 96868), which is the point here.
target_compile_options(dmu_agent_kinds PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-missing-field-initializers>)
target_include_directories(dmu_agent_kinds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_agent_kinds PUBLIC dmu_core yaml-cpp Eigen3::Eigen PRIVATE dmu::warnings)

add_executable(dmu-agent main.cpp)
target_link_libraries(dmu-agent PRIVATE dmu::agent_kinds dmu::core dmu::common dmu::dds
  CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-agent)
