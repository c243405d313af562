# The walk-through's example kind (docs/adding-an-agent-kind.md), compiled and tested so that
# the document cannot drift: dmu_example_tests runs the agent contract over it and checks that
# the document quotes these files and the outputs as they are. Never in the shipped registry.
dmu_unit_tests(example SOURCES src/hold.cpp test_hold.cpp
  ${PROJECT_SOURCE_DIR}/agents/test/agent_contract.cpp
  LINK dmu::agents dmu::blackboard dmu::scenario)
target_include_directories(dmu_example_tests PRIVATE include ${PROJECT_SOURCE_DIR}/agents/test)
target_compile_definitions(dmu_example_tests PRIVATE DMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# As for dmu::agents: designated initialisers leave the other fields at their defaults.
target_compile_options(dmu_example_tests PRIVATE
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-missing-field-initializers>)
