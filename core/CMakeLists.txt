add_library(dmu_core STATIC
  src/model.cpp
  src/blackboard.cpp
  src/scenario.cpp
  src/agents.cpp
  src/agent_runtime.cpp
  src/session.cpp
  src/inprocess_bus.cpp)
add_library(dmu::core ALIAS dmu_core)
target_include_directories(dmu_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_core PUBLIC yaml-cpp Threads::Threads PRIVATE dmu::warnings)
