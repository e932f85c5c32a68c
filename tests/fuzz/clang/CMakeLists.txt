# Standalone project that builds the libFuzzer binaries of tests/fuzz with clang
# (tests/fuzz/CMakeLists.txt adds it with ExternalProject_Add). The project's sources each
# target exercises and the protobuf messages are compiled here, instrumented, so coverage
# guides the fuzzer through both the wire parsing and the checks; libprotobuf, gRPC, spdlog
# and the C++ runtime are the system's, shared with the GCC build (same libstdc++ ABI).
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
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Boost 1.70 REQUIRED)  # Beast, Asio: header-only
find_package(gRPC CONFIG REQUIRED)

# Messages only (no gRPC plugin): the targets parse requests, they do not serve them.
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
set(decoder_srcs
  ${server}/sensors/proto_conversion.cpp
  ${server}/sensors/stream_order.cpp
  ${server}/sensors/types.cpp
  ${server}/core/so3.cpp
  ${server}/core/se3.cpp)

# One instrumented binary per target in tests/fuzz; the project's sources it exercises are
# compiled in (instrumented), the libraries below are the system's.
function(rmgs_fuzzer target)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${target} ${RMGS_SOURCE_DIR}/tests/fuzz/fuzz_${target}.cpp ${F_SOURCES})
  target_include_directories(fuzz_${target} PRIVATE ${server})
  target_include_directories(fuzz_${target} SYSTEM PRIVATE ${gen_dir}
    $<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_options(fuzz_${target} PRIVATE ${fuzz_flags})
  target_link_options(fuzz_${target} PRIVATE ${fuzz_flags})
  target_link_libraries(fuzz_${target} PRIVATE ${F_LIBS})
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${RMGS_FUZZ_OUTPUT_DIR})
endfunction()

rmgs_fuzzer(sensor_packets SOURCES ${decoder_srcs} ${gen_srcs}
  LIBS protobuf::libprotobuf Eigen3::Eigen)
rmgs_fuzzer(sensor_stream
  SOURCES ${decoder_srcs} ${gen_srcs} ${server}/service/raw_request.cpp
    ${server}/service/sensor_ingest.cpp
  LIBS protobuf::libprotobuf Eigen3::Eigen gRPC::grpc++ spdlog::spdlog)
rmgs_fuzzer(viewer_requests
  SOURCES ${server}/viewer/http_routes.cpp ${server}/viewer/web_files.cpp
    ${server}/viewer/client_message.cpp ${server}/core/remote_text.cpp
  LIBS Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog Boost::boost)
