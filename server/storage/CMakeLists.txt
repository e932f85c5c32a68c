# Files and the map store: PLY and TUM files, the SQLite MapStore and the viewer's tile codec.
file(GLOB RMGS_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_storage SOURCES ${RMGS_STORAGE_SOURCES}
  PUBLIC rmgs_core rmgs_map
  PRIVATE SQLite::SQLite3 PkgConfig::ZSTD opencv_core opencv_imgcodecs
          nlohmann_json::nlohmann_json)
