# Executables of the server side, each rmgs_<name>.cpp → build/bin/rmgs-<name>.
rmgs_executable(rmgs-odometry SOURCES rmgs_odometry.cpp
  LIBS rmgs_frontend rmgs_bag rmgs_storage rmgs_sensors rmgs_core)
# Two point clouds or Gaussian maps registered (ours or PCL's GICP), as the loop closer does.
rmgs_executable(rmgs-register SOURCES rmgs_register.cpp LIBS rmgs_loop rmgs_storage rmgs_core)
# rmgs-map and `rmgs run` share the mapping command.
add_library(rmgs_map_command STATIC map_command.cpp)
target_include_directories(rmgs_map_command PUBLIC ${PROJECT_SOURCE_DIR}/server)
target_compile_options(rmgs_map_command PRIVATE ${RMGS_WARNINGS})
target_link_libraries(rmgs_map_command PUBLIC rmgs_service rmgs_render_backends)
rmgs_executable(rmgs-map SOURCES rmgs_map.cpp LIBS rmgs_map_command)
rmgs_executable(rmgs SOURCES rmgs.cpp LIBS rmgs_map_command)
rmgs_executable(rmgs-server SOURCES rmgs_server.cpp
  LIBS rmgs_service rmgs_viewer rmgs_render_backends gRPC::grpc++_reflection)
target_compile_definitions(rmgs-server PRIVATE RMGS_VERSION="${PROJECT_VERSION}")
