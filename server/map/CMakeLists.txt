# The map data model: containers only (DESIGN.md §3).
file(GLOB RMGS_MAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(RMGS_MAP_SOURCES)
  rmgs_module(rmgs_map SOURCES ${RMGS_MAP_SOURCES} PUBLIC rmgs_core)
else()
  add_library(rmgs_map INTERFACE)
  target_include_directories(rmgs_map INTERFACE ${PROJECT_SOURCE_DIR}/server)
  target_link_libraries(rmgs_map INTERFACE rmgs_core)
endif()
