# Fault injection (label `faults`): real processes killed and resumed; each test on a DDS
# domain of its own.
add_executable(dmu_fault_tests test_resume.cpp test_hosts.cpp test_kills.cpp)
target_link_libraries(dmu_fault_tests PRIVATE dmu::session nlohmann_json::nlohmann_json SQLite::SQLite3
  GTest::gtest_main
  dmu::warnings)
target_include_directories(dmu_fault_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(dmu_fault_tests PRIVATE
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_JOURNAL_EXE="$<TARGET_FILE:dmu-journal>"
  DMU_CTL_EXE="$<TARGET_FILE:dmu-ctl>"
  DMU_OPERATOR_EXE="$<TARGET_FILE:dmu-operator>"
  DMU_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/tests/scenarios"
  DMU_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
add_dependencies(dmu_fault_tests dmu-blackboard dmu-agent dmu-journal dmu-operator dmu-ctl)
# RUN_SERIAL: realtime sessions and timed kills, on a 2-core CI machine, alone.
gtest_discover_tests(dmu_fault_tests PROPERTIES LABELS faults TIMEOUT 300 RUN_SERIAL TRUE)
