# The SpaceMouse bridge against a fake spacenavd: the real libspnav on the client side, our
# daemon on the other end of the UNIX socket.
add_executable(dmu-fake-spacenavd ../support/fake_spacenavd.cpp)
target_link_libraries(dmu-fake-spacenavd PRIVATE CLI11::CLI11 dmu::warnings)

add_executable(dmu_spnav_tests test_spnav.cpp)
target_link_libraries(dmu_spnav_tests PRIVATE dmu::spnav GTest::gtest_main dmu::warnings)
target_include_directories(dmu_spnav_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_compile_definitions(dmu_spnav_tests PRIVATE
  DMU_FAKE_SPACENAVD_EXE="$<TARGET_FILE:dmu-fake-spacenavd>")
add_dependencies(dmu_spnav_tests dmu-fake-spacenavd)
gtest_discover_tests(dmu_spnav_tests PROPERTIES LABELS integration TIMEOUT 60)

# dmu-operator as a process: the fake spacenavd, the keyboard (a FIFO) and recordings driving
# sessions of real dmu-blackboard and dmu-agent processes.
add_executable(dmu_operator_tests test_operator_processes.cpp)
target_link_libraries(dmu_operator_tests PRIVATE dmu::session dmu::agents nlohmann_json::nlohmann_json GTest::gtest_main
  dmu::warnings)
target_include_directories(dmu_operator_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_compile_definitions(dmu_operator_tests PRIVATE
  DMU_FAKE_SPACENAVD_EXE="$<TARGET_FILE:dmu-fake-spacenavd>"
  DMU_OPERATOR_EXE="$<TARGET_FILE:dmu-operator>"
  DMU_BLACKBOARD_EXE="$<TARGET_FILE:dmu-blackboard>"
  DMU_AGENT_EXE="$<TARGET_FILE:dmu-agent>"
  DMU_TEST_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/../scenarios"
  DMU_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  DMU_NETNS_HOSTS="${PROJECT_SOURCE_DIR}/deploy/netns-hosts.sh")
add_dependencies(dmu_operator_tests dmu-fake-spacenavd dmu-operator dmu-blackboard dmu-agent)
gtest_discover_tests(dmu_operator_tests PROPERTIES LABELS integration TIMEOUT 120)
