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
  cuda_backend.cpp
  register_backend.cpp)
