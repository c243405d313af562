# dmu-launch: a whole session from one file (README.md). The logic is the library, tested in
# tests/launcher/; the executable is its command line.
add_library(dmu_launch STATIC src/session.cpp src/supervisor.cpp src/posix_system.cpp)
add_library(dmu::launch ALIAS dmu_launch)
target_include_directories(dmu_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_launch PRIVATE dmu::common yaml-cpp dmu::warnings)

# The build tree's root as seen from dmu-launch's folder: how `run: [dmu-agent, ...]` finds the
# dmu-agent of the same build.
file(RELATIVE_PATH DMU_LAUNCH_TO_BUILD_ROOT ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_BINARY_DIR})
add_executable(dmu-launch main.cpp)
target_compile_definitions(dmu-launch PRIVATE DMU_LAUNCH_TO_BUILD_ROOT="${DMU_LAUNCH_TO_BUILD_ROOT}")
target_link_libraries(dmu-launch PRIVATE dmu::launch CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-launch)
