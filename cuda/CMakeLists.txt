# The CUDA render backend (cuda_backend.hpp); built when RMGS_WITH_CUDA finds nvcc.
# Kernels are in the .cu files; the host side that touches Eigen (the Backend, the camera
# block) is plain C++, so nvcc never compiles Eigen.
find_package(CUDAToolkit REQUIRED)
include(sources.cmake)
add_library(rmgs_cuda ${RMGS_CUDA_KERNEL_SOURCES} ${RMGS_CUDA_HOST_SOURCES})
target_include_directories(rmgs_cuda PUBLIC ${PROJECT_SOURCE_DIR})
set_target_properties(rmgs_cuda PROPERTIES CUDA_STANDARD 17
  CUDA_ARCHITECTURES "${RMGS_CUDA_ARCHITECTURES}")
target_compile_definitions(rmgs_cuda PRIVATE RMGS_CUDA_MIN_COMPUTE=${RMGS_CUDA_MIN_COMPUTE})
# --extended-lambda is not needed (no device lambdas cross the host boundary);
# -lineinfo keeps kernels attributable in profilers at no runtime cost.
target_compile_options(rmgs_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:${RMGS_WARNINGS}>
  $<$<COMPILE_LANGUAGE:CUDA>:-lineinfo>)
target_link_libraries(rmgs_cuda PUBLIC rmgs_render rmgs_map rmgs_core CUDA::cudart)
# register_backend.cpp registers "cuda" with render::make_backend from a static object:
# link this library through rmgs_render_backends (whole archive), never plainly.
