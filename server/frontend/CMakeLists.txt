# The LIV front-end: IMU (init, propagation, undistortion), LiDAR (voxel map, LIO update),
# visual (photometric update) and the sequential IESKF estimator.
file(GLOB_RECURSE RMGS_FRONTEND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_frontend SOURCES ${RMGS_FRONTEND_SOURCES} PUBLIC rmgs_core rmgs_sensors TBB::tbb
  opencv_core opencv_imgproc  # visual/: cv::Mat images, pyramids
  PRIVATE opencv_imgcodecs opencv_calib3d)  # decoding and undistorting camera images
