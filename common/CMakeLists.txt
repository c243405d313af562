# dmu::common: number text, HTML text, JSON text, YAML field readers and signal handling, the
# lowest library (README.md).
add_library(dmu_common STATIC src/number_text.cpp src/signals.cpp src/html_text.cpp
  src/yaml_fields.cpp src/json_text.cpp)
add_library(dmu::common ALIAS dmu_common)
target_include_directories(dmu_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_common PUBLIC yaml-cpp nlohmann_json::nlohmann_json PRIVATE dmu::warnings)
# The tests (common/test) are added by the root CMakeLists.txt, after GoogleTest is found.
