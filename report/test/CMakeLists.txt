dmu_unit_tests(report SOURCES test_report.cpp LINK dmu::report nlohmann_json::nlohmann_json)
