# The C++ client of the Slam service (proto/rmgs/v1/slam.proto): sessions, sensor streams,
# status watching, map listing and export. Used by client/tools and by robots.
file(GLOB RMGS_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_client
  SOURCES ${RMGS_CLIENT_SOURCES}
  PUBLIC rmgs_sensors rmgs_proto rmgs_core gRPC::grpc++)
