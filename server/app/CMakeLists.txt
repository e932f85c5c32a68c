# Executables of the server side, each rmgs_<name>.cpp → build/bin/rmgs-<name>.
rmgs_executable(rmgs-odometry SOURCES rmgs_odometry.cpp
  LIBS rmgs_frontend rmgs_bag rmgs_storage rmgs_sensors rmgs_core)
rmgs_executable(rmgs-map SOURCES rmgs_map.cpp
  LIBS rmgs_service rmgs_render_backends)
rmgs_executable(rmgs-server SOURCES rmgs_server.cpp
  LIBS rmgs_service rmgs_render_backends gRPC::grpc++_reflection)
