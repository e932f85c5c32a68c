# The wire contract: C++ from protoc and grpc_cpp_plugin, into rmgs_proto.
set(RMGS_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/rmgs/v1/sensor.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/rmgs/v1/map.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/rmgs/v1/slam.proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)

set(GEN_SRCS)
foreach(proto ${RMGS_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  set(out ${GEN_DIR}/rmgs/v1/${stem})
  list(APPEND GEN_SRCS ${out}.pb.cc ${out}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${GEN_DIR}
      --grpc_out=${GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${proto} protobuf::protoc
    COMMENT "protoc ${stem}.proto"
    VERBATIM)
endforeach()

add_library(rmgs_proto ${GEN_SRCS})
target_include_directories(rmgs_proto SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(rmgs_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
