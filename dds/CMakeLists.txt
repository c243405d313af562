add_library(dmu_dds STATIC src/convert.cpp src/dds_bus.cpp)
add_library(dmu::dds ALIAS dmu_dds)
target_include_directories(dmu_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_dds PUBLIC dmu::agents dmu::protocol dmu::msg PRIVATE dmu::warnings)
