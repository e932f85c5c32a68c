# Fuzz targets (issues 6 and 18), each over what a network client sends:
#   sensor_packets   the proto -> sensors decoder and the stream-order check
#   sensor_stream    the gRPC layer of StreamSensors: raw stream messages -> SensorIngest
#   viewer_requests  the viewer's HTTP router, WebSocket frames and control messages
# For each, fuzz.<target>_corpus replays corpus/<target>/ through the target built with the
# main compiler and the real sources (always); fuzz.<target>_run is a short libFuzzer run
# (ASan + UBSan) from a copy of the corpus, when clang++ with libFuzzer is found. Those
# binaries come from the standalone project in clang/ because one CMake project has one C++
# compiler.
set(RMGS_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(RMGS_FUZZ_TARGETS sensor_packets sensor_stream viewer_requests)
set(fuzz_libs_sensor_packets rmgs_sensors)
set(fuzz_libs_sensor_stream rmgs_service)
set(fuzz_libs_viewer_requests rmgs_viewer)

foreach(target ${RMGS_FUZZ_TARGETS})
  set(exe rmgs_fuzz_replay_${target})
  add_executable(${exe} fuzz_${target}.cpp replay_main.cpp)
  target_compile_options(${exe} PRIVATE ${RMGS_WARNINGS})
  target_link_libraries(${exe} PRIVATE ${fuzz_libs_${target}})
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz.${target}_corpus COMMAND ${exe} ${RMGS_FUZZ_CORPUS}/${target})
  set_tests_properties(fuzz.${target}_corpus PROPERTIES TIMEOUT 60 LABELS fuzz)
endforeach()

# Writes corpus/sensor_packets/ (run by hand; the seeds are committed). The other corpora
# come from make_network_seeds.py.
add_executable(rmgs_fuzz_make_seeds EXCLUDE_FROM_ALL make_seeds.cpp)
target_compile_options(rmgs_fuzz_make_seeds PRIVATE ${RMGS_WARNINGS})
target_link_libraries(rmgs_fuzz_make_seeds PRIVATE rmgs_sensors)
set_target_properties(rmgs_fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
option(RMGS_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz when clang++ is found" ON)
set(RMGS_FUZZ_CLANG "" CACHE FILEPATH "clang++ for the libFuzzer targets (empty: search PATH)")
if(RMGS_BUILD_FUZZERS AND NOT RMGS_FUZZ_CLANG)
  find_program(RMGS_FUZZ_CLANG_FOUND NAMES clang++ clang++-18 clang++-17 clang++-16 clang++-15 clang++-14)
  if(RMGS_FUZZ_CLANG_FOUND)
    set(RMGS_FUZZ_CLANG ${RMGS_FUZZ_CLANG_FOUND})
  endif()
endif()
if(RMGS_BUILD_FUZZERS AND RMGS_FUZZ_CLANG AND NOT RMGS_FUZZ_CLANG_WORKS STREQUAL RMGS_FUZZ_CLANG)
  # A compiler that is found but cannot link -fsanitize=fuzzer (no compiler-rt) is skipped,
  # not a build failure.
  set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe)
  file(WRITE ${probe_dir}/probe.cpp
    "#include <cstddef>\n#include <cstdint>\n"
    "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(
    COMMAND ${RMGS_FUZZ_CLANG} -fsanitize=fuzzer,address,undefined ${probe_dir}/probe.cpp -o ${probe_dir}/probe
    RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT probe_rc EQUAL 0)
    message(STATUS "RMGS: ${RMGS_FUZZ_CLANG} cannot link -fsanitize=fuzzer: libFuzzer targets skipped")
    set(RMGS_FUZZ_CLANG "")
  else()  # probed once per compiler, not at every configure
    set(RMGS_FUZZ_CLANG_WORKS ${RMGS_FUZZ_CLANG} CACHE INTERNAL "")
  endif()
endif()

if(RMGS_BUILD_FUZZERS AND RMGS_FUZZ_CLANG)
  message(STATUS "RMGS: libFuzzer targets with ${RMGS_FUZZ_CLANG}")
  include(ExternalProject)
  set(fuzz_bins)
  foreach(target ${RMGS_FUZZ_TARGETS})
    list(APPEND fuzz_bins ${PROJECT_BINARY_DIR}/tests/fuzz_${target})
  endforeach()
  set(fuzz_launcher)
  if(CCACHE_PROGRAM)
    set(fuzz_launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CCACHE_PROGRAM})
  endif()
  ExternalProject_Add(rmgs_fuzzers
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/clang
    BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/clang
    CMAKE_ARGS
      -DCMAKE_CXX_COMPILER=${RMGS_FUZZ_CLANG}
      ${fuzz_launcher}
      -DCMAKE_BUILD_TYPE=
      -DRMGS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DRMGS_FUZZ_OUTPUT_DIR=${PROJECT_BINARY_DIR}/tests
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON  # the sources live outside the sub-build's view of the tree
    BUILD_BYPRODUCTS ${fuzz_bins})
  foreach(target ${RMGS_FUZZ_TARGETS})
    add_test(NAME fuzz.${target}_run
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${PROJECT_BINARY_DIR}/tests/fuzz_${target}
        ${RMGS_FUZZ_CORPUS}/${target} ${CMAKE_CURRENT_BINARY_DIR}/run_${target} 20)
    set_tests_properties(fuzz.${target}_run PROPERTIES TIMEOUT 120 LABELS fuzz)
  endforeach()
else()
  message(STATUS "RMGS: no libFuzzer (RMGS_BUILD_FUZZERS off or no usable clang++): fuzz.*_run skipped")
endif()
