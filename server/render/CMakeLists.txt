# The differentiable rasterizer: Backend interface, CPU backend, losses, sparse Adam.
file(GLOB_RECURSE RMGS_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_render SOURCES ${RMGS_RENDER_SOURCES} PUBLIC rmgs_core rmgs_map TBB::tbb)
# The vector kernels are built for AVX2 or AVX-512 with FMA (chosen at run time); contraction
# lets a*b+c become one FMA inside them. Portable and double code has no FMA instruction to use, so
# the reference (double) path is unchanged.
set_source_files_properties(cpu/forward.cpp cpu/backward.cpp cpu/projection.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
