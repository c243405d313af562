# dmu-verify: the independent re-check of a session (README.md says what it may depend on).
add_library(dmu_verify STATIC src/frames.cpp src/raycast.cpp src/scene.cpp src/path.cpp
  src/view.cpp src/verify.cpp)
add_library(dmu::verify ALIAS dmu_verify)
target_include_directories(dmu_verify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# dmu::session for the scenario parser and the journal reader only.
target_link_libraries(dmu_verify PUBLIC dmu::session dmu::scenario nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE dmu::common fcl yaml-cpp urdfdom::urdfdom_model dmu::warnings)

add_executable(dmu-verify src/main.cpp)
target_link_libraries(dmu-verify PRIVATE dmu::verify CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-verify)
# The tests (verify/test) are added by the root CMakeLists.txt, after GoogleTest is found.
