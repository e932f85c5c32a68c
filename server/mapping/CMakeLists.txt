# The mapping back-end (DESIGN.md §3): voxel-PCA priors, keyframes, cascaded initialization.
# Depends on core, map and render only, never on the front-end.
file(GLOB_RECURSE RMGS_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_mapping SOURCES ${RMGS_MAPPING_SOURCES} PUBLIC rmgs_core rmgs_map rmgs_render)
# ffm/: the feed-forward model runs on OpenCV DNN (ONNX); kept private to the module.
target_link_libraries(rmgs_mapping PRIVATE opencv_dnn opencv_imgproc opencv_core)
