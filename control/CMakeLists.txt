# The client end of the control channel (README.md): the library dmu-ctl and the viewer share,
# and dmu-ctl itself.
add_library(dmu_control STATIC src/control_client.cpp)
add_library(dmu::control ALIAS dmu_control)
target_include_directories(dmu_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_control PUBLIC dmu::protocol PRIVATE dmu::warnings)

# dmu-ctl: the control channel from a shell (agent table, pause/work, rates, targets, stop).
add_executable(dmu-ctl ctl_main.cpp)
target_link_libraries(dmu-ctl PRIVATE dmu::control dmu::common dmu::dds CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-ctl RUNTIME DESTINATION bin)
