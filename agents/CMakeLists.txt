add_executable(dmu-agent main.cpp)
target_link_libraries(dmu-agent PRIVATE dmu::core dmu::common dmu::dds CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-agent)
