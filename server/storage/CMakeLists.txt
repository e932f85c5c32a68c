# Files and the map store: PLY and TUM files (and later SQLite, tile codec).
file(GLOB RMGS_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_storage SOURCES ${RMGS_STORAGE_SOURCES} PUBLIC rmgs_core rmgs_map)
