add_executable(dmu-blackboard main.cpp)
target_link_libraries(dmu-blackboard PRIVATE dmu::core dmu::dds CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-blackboard)
