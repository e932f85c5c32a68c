# The CUDA backend's sources, shared by the real build (cuda/CMakeLists.txt, nvcc) and the
# CPU emulation build (cuda/emulation/CMakeLists.txt, g++), so the two cannot drift apart.
set(RMGS_CUDA_KERNEL_SOURCES  # .cu: kernels and their launch code
  device_query.cu
  projection.cu
  tile_binning.cu
  forward.cu
  backward.cu
  losses.cu
  sparse_adam.cu
  map_ops.cu)
set(RMGS_CUDA_HOST_SOURCES  # plain C++: the Backend, the camera block, the registration
  rasterizer.cpp
  device_gaussians_io.cpp
  cuda_backend.cpp
  register_backend.cpp)

# GPU code in the build (CMake's CUDA_ARCHITECTURES): machine code (SASS) for each -real
# entry, PTX for each -virtual one, which the driver JIT-compiles for newer GPUs (once; it
# caches the result). The default covers Turing (7.5, PTX) through Hopper (9.0): RTX 20xx
# to 40xx, A100, L4/L40, H100/H200, and newer GPUs through the 9.0 PTX. CUDA 13 itself
# supports nothing older than 7.5.
set(RMGS_CUDA_ARCHITECTURES "75-virtual;80-real;86-real;89-real;90-real;90-virtual" CACHE STRING
  "GPU code the CUDA backend is built with (CMake CUDA_ARCHITECTURES syntax)")
# The oldest compute capability among them (major * 10 + minor), for the device check
# (cuda/device_query.hpp); 0 when no entry is a number (e.g. "native").
set(RMGS_CUDA_MIN_COMPUTE 0)
foreach(arch ${RMGS_CUDA_ARCHITECTURES})
  string(REGEX MATCH "^[0-9]+" cc "${arch}")
  if(cc AND (RMGS_CUDA_MIN_COMPUTE EQUAL 0 OR cc LESS RMGS_CUDA_MIN_COMPUTE))
    set(RMGS_CUDA_MIN_COMPUTE ${cc})
  endif()
endforeach()
