# libspnav (Debian: libspnav-dev) ships neither a CMake package nor a pkg-config file.
find_path(SPNAV_INCLUDE_DIR spnav.h)
find_library(SPNAV_LIBRARY spnav)
if(NOT SPNAV_INCLUDE_DIR OR NOT SPNAV_LIBRARY)
  message(FATAL_ERROR
    "libspnav not found (spnav.h: ${SPNAV_INCLUDE_DIR}, libspnav: ${SPNAV_LIBRARY}). "
    "The operator bridge reads the SpaceMouse through it: install the Debian package "
    "libspnav-dev (apt-get install libspnav-dev), or point SPNAV_INCLUDE_DIR and "
    "SPNAV_LIBRARY at another installation.")
endif()

add_library(dmu_spnav STATIC spnav_device.cpp)
add_library(dmu::spnav ALIAS dmu_spnav)
target_include_directories(dmu_spnav PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# PUBLIC: users may call libspnav directly on the connection a device holds (tests do).
target_include_directories(dmu_spnav SYSTEM PUBLIC ${SPNAV_INCLUDE_DIR})
target_link_libraries(dmu_spnav PUBLIC dmu::agents ${SPNAV_LIBRARY} PRIVATE dmu::warnings)

# dmu-operator: the operator agent process (SpaceMouse, keyboard, replay).
add_executable(dmu-operator operator_main.cpp)
target_link_libraries(dmu-operator PRIVATE dmu::spnav dmu::agents dmu::common dmu::dds CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-operator RUNTIME DESTINATION bin)

