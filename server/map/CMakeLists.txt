# The map data model: containers only (DESIGN.md §3), header-only templates so the
# rasterizer can use them in float and double.
add_library(rmgs_map INTERFACE)
target_include_directories(rmgs_map INTERFACE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(rmgs_map INTERFACE rmgs_core)
