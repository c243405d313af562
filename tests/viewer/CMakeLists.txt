# The viewer: its messages and controls (unit), its service with the real web server over the
# in-process bus (no DDS), and, with Playwright and Debian's chromium, the page against real
# processes (e2e, in viewer/web's Node test runner).
add_executable(dmu_viewer_tests test_viewer_model.cpp test_viewer_service.cpp)
target_link_libraries(dmu_viewer_tests PRIVATE dmu::web_server dmu::viewer_model dmu::report dmu::session
  Boost::headers GTest::gtest_main dmu::warnings)
target_compile_definitions(dmu_viewer_tests PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW
  BOOST_ASIO_NO_DEPRECATED DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
target_include_directories(dmu_viewer_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
gtest_discover_tests(dmu_viewer_tests PROPERTIES LABELS "unit;viewer" TIMEOUT 60)

# The page in Debian's chromium (playwright-core from the page's node_modules) against real
# dmu-blackboard, dmu-agent and dmu-viewer processes. DMU_SCREENSHOT_DIR, when set in the
# environment, receives the screenshots docs/ shows (deploy/viewer-screenshots.sh).
if(DMU_BUILD_VIEWER_PAGE)
  find_program(NODE_EXECUTABLE node REQUIRED)
  add_test(NAME viewer.e2e
    COMMAND ${NODE_EXECUTABLE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/e2e/viewer.test.mjs)
  # RUN_SERIAL: chromium drawing in software takes both cores of a CI machine, and the
  # realtime tests beside it would miss their ticks.
  set_tests_properties(viewer.e2e PROPERTIES LABELS "integration;viewer" TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "DMU_BLACKBOARD_EXE=$<TARGET_FILE:dmu-blackboard>;DMU_AGENT_EXE=$<TARGET_FILE:dmu-agent>;DMU_VIEWER_EXE=$<TARGET_FILE:dmu-viewer>;DMU_CTL_EXE=$<TARGET_FILE:dmu-ctl>;DMU_SCENARIOS_DIR=${PROJECT_SOURCE_DIR}/scenarios;DMU_TEST_SCENARIOS=${PROJECT_SOURCE_DIR}/tests/scenarios;DMU_NODE_MODULES=${DMU_VIEWER_NODE_MODULES}")
endif()
