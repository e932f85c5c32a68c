# Loop closure on the Gaussian map (DESIGN.md §1, PAPER.md Sec. III-D): candidate search,
# target sets, Gaussian-GICP, the Ceres pose graph, and the LoopCloser that ties them to
# the map actor. Depends on core and map (never on mapping or service), and on storage for
# reading PLY point clouds.
file(GLOB RMGS_LOOP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(RMGS_LOOP_SOURCES)
  rmgs_module(rmgs_loop
    SOURCES ${RMGS_LOOP_SOURCES}
    PUBLIC rmgs_core rmgs_map Ceres::ceres
    PRIVATE rmgs_storage TBB::tbb ${PCL_LIBRARIES})
  target_include_directories(rmgs_loop SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(rmgs_loop PRIVATE ${PCL_DEFINITIONS})
endif()
