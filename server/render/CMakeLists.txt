# The differentiable rasterizer: Backend interface, CPU backend, losses, sparse Adam.
file(GLOB_RECURSE RMGS_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_render SOURCES ${RMGS_RENDER_SOURCES} PUBLIC rmgs_core rmgs_map TBB::tbb)
