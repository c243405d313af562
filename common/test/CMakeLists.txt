# dmu::common's tests: the number text against reading it back and against printf, the stop
# flag against real signals, the HTML escaping, the YAML field readers, the JSON text.
include(GoogleTest)
add_executable(dmu_common_tests test_number_text.cpp test_signals.cpp test_html_text.cpp
  test_yaml_fields.cpp test_json_text.cpp)
target_link_libraries(dmu_common_tests PRIVATE dmu::common GTest::gtest_main dmu::warnings)
gtest_discover_tests(dmu_common_tests PROPERTIES LABELS unit TIMEOUT 60)
