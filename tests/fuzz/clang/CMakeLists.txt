# Standalone project that builds the libFuzzer binary for fuzz_sensor_packets.cpp with clang
# (tests/fuzz/CMakeLists.txt adds it with ExternalProject_Add). The decoder sources and the
# protobuf messages are compiled here, instrumented, so coverage guides the fuzzer through
# both the wire parsing and the checks; libprotobuf, yaml-cpp and the C++ runtime are the
# system's, shared with the GCC build (same libstdc++ ABI).
cmake_minimum_required(VERSION 3.22)
project(rmgs_fuzzers LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT RMGS_SOURCE_DIR OR NOT RMGS_FUZZ_OUTPUT_DIR)
  message(FATAL_ERROR "set RMGS_SOURCE_DIR (the RMGS tree) and RMGS_FUZZ_OUTPUT_DIR")
endif()

find_package(Protobuf REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)  # headers only: sensor_config.hpp includes config_node.hpp

# Messages only (no gRPC plugin): the target parses requests, it does not serve them.
set(proto_root ${RMGS_SOURCE_DIR}/proto)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs)
foreach(stem sensor map slam)
  set(out ${gen_dir}/rmgs/v1/${stem})
  list(APPEND gen_srcs ${out}.pb.cc)
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h
    COMMAND protobuf::protoc --proto_path=${proto_root} --cpp_out=${gen_dir}
      ${proto_root}/rmgs/v1/${stem}.proto
    DEPENDS ${proto_root}/rmgs/v1/${stem}.proto protobuf::protoc
    COMMENT "protoc ${stem}.proto (fuzz)"
    VERBATIM)
endforeach()

# -O1 and line tables: fast enough to fuzz, readable stack traces. UBSan findings abort so
# that libFuzzer records them as crashes instead of printing and going on.
set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
  -fno-omit-frame-pointer -O1 -gline-tables-only)

set(server ${RMGS_SOURCE_DIR}/server)
add_executable(fuzz_sensor_packets
  ${RMGS_SOURCE_DIR}/tests/fuzz/fuzz_sensor_packets.cpp
  ${server}/sensors/proto_conversion.cpp
  ${server}/sensors/stream_order.cpp
  ${server}/sensors/types.cpp
  ${server}/core/so3.cpp
  ${server}/core/se3.cpp
  ${gen_srcs})
target_include_directories(fuzz_sensor_packets PRIVATE ${server})
target_include_directories(fuzz_sensor_packets SYSTEM PRIVATE ${gen_dir}
  $<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(fuzz_sensor_packets PRIVATE ${fuzz_flags})
target_link_options(fuzz_sensor_packets PRIVATE ${fuzz_flags})
target_link_libraries(fuzz_sensor_packets PRIVATE protobuf::libprotobuf Eigen3::Eigen)
set_target_properties(fuzz_sensor_packets PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${RMGS_FUZZ_OUTPUT_DIR})
