cmake_minimum_required(VERSION 3.22)
# C as well as CXX: Debian's PCL config pulls VTK, whose MPI check needs a C compiler.
project(rmgs VERSION 0.1.0 LANGUAGES C CXX)

set(RMGS_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA backend in cuda/: AUTO (when nvcc is found), ON, OFF")
set_property(CACHE RMGS_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)
option(RMGS_BUILD_TESTS "Build the GoogleTest suites under tests/" ON)
option(RMGS_BUILD_BENCH "Build the benchmarks under bench/" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings for our own targets only (third-party headers come in as SYSTEM).
set(RMGS_WARNINGS -Wall -Wextra)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(TBB REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn)
find_package(embree 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(SQLite3 REQUIRED)  # the map store (server/storage)
find_package(Ceres REQUIRED)    # the loop-closure pose graph (server/loop)
# Loop closure's k-d trees and the GICP baseline of rmgs-register (server/loop, bench/).
find_package(PCL REQUIRED COMPONENTS common kdtree search registration io)

# CUDA: AUTO builds cuda/ when nvcc is found.
set(RMGS_HAVE_CUDA OFF)
if(NOT RMGS_WITH_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER)
    find_program(RMGS_NVCC nvcc HINTS /usr/local/cuda/bin ENV CUDA_HOME PATH_SUFFIXES bin)
    if(RMGS_NVCC)
      set(CMAKE_CUDA_COMPILER ${RMGS_NVCC})
    endif()
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    set(RMGS_HAVE_CUDA ON)
  elseif(RMGS_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "RMGS_WITH_CUDA=ON but no CUDA compiler (nvcc) was found")
  endif()
endif()
message(STATUS "RMGS: CUDA backend ${RMGS_HAVE_CUDA} (RMGS_WITH_CUDA=${RMGS_WITH_CUDA})")

# Helper: a library of one module, with our warnings and the include roots server/ and client/.
function(rmgs_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  if(NOT M_SOURCES)
    message(FATAL_ERROR "RMGS: module ${name} has no sources")
  endif()
  add_library(${name} ${M_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/server ${PROJECT_SOURCE_DIR}/client)
  target_compile_options(${name} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${RMGS_WARNINGS}>)
  target_link_libraries(${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
endfunction()

function(rmgs_executable name)
  cmake_parse_arguments(E "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${E_SOURCES})
  target_compile_options(${name} PRIVATE ${RMGS_WARNINGS})
  target_link_libraries(${name} PRIVATE ${E_LIBS})
  install(TARGETS ${name} RUNTIME DESTINATION bin)  # cmake --install build --prefix /opt/rmgs
endfunction()

install(DIRECTORY config/ DESTINATION share/rmgs/config)
install(FILES README.md DESTINATION share/doc/rmgs)
install(DIRECTORY docs/ DESTINATION share/doc/rmgs/docs)
install(FILES deploy/rmgs-server.service DESTINATION share/rmgs/deploy)
# The built viewer (deploy/build.sh runs `npm run build`), where rmgs-server looks first.
install(DIRECTORY web/dist/ DESTINATION share/rmgs/web OPTIONAL)

add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

# An INTERFACE target `name` with every render backend: rmgs_render (CPU) and, when given,
# `cuda_lib`. A CUDA backend registers itself with render::make_backend from a static
# object that nothing references by name, and a static archive's unreferenced objects are
# dropped by the linker, so it is linked WHOLE_ARCHIVE (CMake >= 3.24 LINK_LIBRARY
# feature: --whole-archive ... --no-whole-archive around it). Link only such a target,
# never the CUDA library directly as well: CMake refuses one library with and without the
# feature.
function(rmgs_backends_target name)
  add_library(${name} INTERFACE)
  target_link_libraries(${name} INTERFACE rmgs_render)
  foreach(cuda_lib ${ARGN})
    if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.24)
      target_link_libraries(${name} INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,${cuda_lib}>")
    else()  # GNU ld / lld spelling of the same
      target_link_libraries(${name} INTERFACE
        "-Wl,--whole-archive" ${cuda_lib} "-Wl,--no-whole-archive")
    endif()
  endforeach()
endfunction()

if(RMGS_HAVE_CUDA)
  add_subdirectory(cuda)
endif()
# The CUDA backend on the CPU emulation, for tests (cuda/emulation/CMakeLists.txt).
option(RMGS_CUDA_EMULATION "Build tests/cuda a second time against the CPU emulation of CUDA" ON)
if(RMGS_CUDA_EMULATION AND RMGS_BUILD_TESTS)
  add_subdirectory(cuda/emulation)
endif()

# Every render backend this build has, for executables and tests.
if(RMGS_HAVE_CUDA)
  rmgs_backends_target(rmgs_render_backends rmgs_cuda)
else()
  rmgs_backends_target(rmgs_render_backends)
endif()

if(RMGS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RMGS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
