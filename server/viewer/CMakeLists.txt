# The browser viewer's server side (DESIGN.md §7, web/PROTOCOL.md): Boost.Beast HTTP +
# WebSocket, the Publisher of versioned tiles. Depends on core, map and storage (the tile
# codec) only; service implements its Catalog.
find_package(Boost 1.70 REQUIRED)  # Beast and Asio are header-only
file(GLOB RMGS_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_viewer SOURCES ${RMGS_VIEWER_SOURCES}
  PUBLIC rmgs_core rmgs_map rmgs_storage Boost::boost nlohmann_json::nlohmann_json)
# The source tree's built web app, the last default for --web-root (web_files.hpp).
target_compile_definitions(rmgs_viewer PRIVATE RMGS_SOURCE_WEB_DIST="${PROJECT_SOURCE_DIR}/web/dist")
# The built web app (npm run build in web/), when present, installs beside the config.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/dist/ DESTINATION share/rmgs/web OPTIONAL)
