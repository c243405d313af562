# The viewer's logic: the messages for the browsers and the glue to a ViewerBus. No DDS.
add_library(dmu_viewer_model STATIC src/viewer_model.cpp)
add_library(dmu::viewer_model ALIAS dmu_viewer_model)
target_include_directories(dmu_viewer_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dmu_viewer_model PUBLIC dmu::agents dmu::protocol nlohmann_json::nlohmann_json
  PRIVATE dmu::warnings)

# HTTP + WebSocket (Boost.Beast), one translation unit: Beast is slow to compile.
add_library(dmu_web_server STATIC src/web_server.cpp src/viewer_service.cpp)
add_library(dmu::web_server ALIAS dmu_web_server)
target_include_directories(dmu_web_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(dmu_web_server PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW
  BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(dmu_web_server PUBLIC dmu::viewer_model PRIVATE dmu::control Boost::headers
  Threads::Threads dmu::warnings)

add_executable(dmu-viewer main.cpp)
target_link_libraries(dmu-viewer PRIVATE dmu::web_server dmu::common dmu::dds CLI11::CLI11 dmu::warnings)
install(TARGETS dmu-viewer RUNTIME DESTINATION bin)

# The page: three.js and uPlot from the npm registry, pinned by package-lock.json, bundled by
# esbuild into web/ beside the executable (where dmu-viewer looks for it).
option(DMU_BUILD_VIEWER_PAGE "Bundle the viewer's page (needs Node.js and npm)" ON)
if(DMU_BUILD_VIEWER_PAGE)
  find_program(NPM_EXECUTABLE npm)
  if(NOT NPM_EXECUTABLE)
    message(FATAL_ERROR "npm not found: the viewer's page is bundled with npm and esbuild. "
      "Install Node.js and npm (deploy/setup.sh does), or configure with "
      "-DDMU_BUILD_VIEWER_PAGE=OFF to build without the page.")
  endif()
  set(DMU_VIEWER_WEB_SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/web)
  set(DMU_VIEWER_WEB_DIR ${CMAKE_CURRENT_BINARY_DIR}/web CACHE INTERNAL "")
  set(DMU_VIEWER_NODE_MODULES ${DMU_VIEWER_WEB_SOURCE}/node_modules CACHE INTERNAL "")
  # npm ci only when the lock file changes; node_modules stays in the source tree (ignored by
  # git) so the tests' Node scripts find playwright-core there.
  add_custom_command(OUTPUT ${DMU_VIEWER_WEB_SOURCE}/node_modules/.package-lock.json
    COMMAND ${NPM_EXECUTABLE} ci --no-audit --no-fund --loglevel=error
    WORKING_DIRECTORY ${DMU_VIEWER_WEB_SOURCE}
    DEPENDS ${DMU_VIEWER_WEB_SOURCE}/package.json ${DMU_VIEWER_WEB_SOURCE}/package-lock.json
    COMMENT "npm ci: the viewer page's packages (package-lock.json)" VERBATIM)
  file(GLOB_RECURSE DMU_VIEWER_PAGE_SOURCES CONFIGURE_DEPENDS ${DMU_VIEWER_WEB_SOURCE}/src/*)
  add_custom_command(OUTPUT ${DMU_VIEWER_WEB_DIR}/viewer.js ${DMU_VIEWER_WEB_DIR}/index.html
    COMMAND ${DMU_VIEWER_WEB_SOURCE}/node_modules/.bin/esbuild ${DMU_VIEWER_WEB_SOURCE}/src/main.js
            --bundle --format=esm --minify --sourcemap --target=es2022 --log-level=warning
            --loader:.css=css --entry-names=viewer --outdir=${DMU_VIEWER_WEB_DIR}
    COMMAND ${CMAKE_COMMAND} -E copy ${DMU_VIEWER_WEB_SOURCE}/index.html ${DMU_VIEWER_WEB_DIR}/index.html
    DEPENDS ${DMU_VIEWER_WEB_SOURCE}/node_modules/.package-lock.json ${DMU_VIEWER_PAGE_SOURCES}
            ${DMU_VIEWER_WEB_SOURCE}/index.html
    COMMENT "esbuild: bundling the viewer's page" VERBATIM)
  add_custom_target(dmu_viewer_page ALL
    DEPENDS ${DMU_VIEWER_WEB_DIR}/viewer.js ${DMU_VIEWER_WEB_DIR}/index.html)
  add_dependencies(dmu-viewer dmu_viewer_page)
  install(DIRECTORY ${DMU_VIEWER_WEB_DIR}/ DESTINATION share/dmu-agents/web)
endif()
