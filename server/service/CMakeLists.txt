# The service layer (DESIGN.md §1-2): wires the modules into runs. Sits on top of every
# server module; only app/ depends on it.
file(GLOB RMGS_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_service
  SOURCES ${RMGS_SERVICE_SOURCES}
  PUBLIC rmgs_core rmgs_sensors rmgs_frontend rmgs_map rmgs_render rmgs_mapping rmgs_loop rmgs_storage
         rmgs_eval rmgs_viewer rmgs_bag rmgs_proto nlohmann_json::nlohmann_json
  PRIVATE rmgs_render_backends opencv_core opencv_imgproc opencv_imgcodecs)
