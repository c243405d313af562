dmu_unit_tests(agents SOURCES test_agents.cpp test_agent_kinds.cpp agent_contract.cpp test_agent_runtime.cpp
  test_operator.cpp test_repulsion.cpp test_head.cpp test_display.cpp test_guide.cpp
  LINK dmu::agents dmu::report dmu::session dmu::scenario dmu::control)
