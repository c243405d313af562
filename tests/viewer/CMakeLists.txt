# The viewer: its messages and controls (unit), its service with the real web server over the
# in-process bus (no DDS), and, with Playwright and Debian's chromium, the page against real
# processes (e2e, in viewer/web's Node test runner).
add_executable(dmu_viewer_tests test_viewer_model.cpp test_viewer_service.cpp)
target_link_libraries(dmu_viewer_tests PRIVATE dmu::web_server dmu::viewer_model dmu::core
  Boost::headers GTest::gtest_main dmu::warnings)
target_compile_definitions(dmu_viewer_tests PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW
  BOOST_ASIO_NO_DEPRECATED DMU_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
target_include_directories(dmu_viewer_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
gtest_discover_tests(dmu_viewer_tests PROPERTIES LABELS "unit;viewer" TIMEOUT 60)
