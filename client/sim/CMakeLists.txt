# Synthetic LiDAR-IMU-camera datasets with ground truth.
file(GLOB RMGS_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_sim
  SOURCES ${RMGS_SIM_SOURCES}
  PUBLIC rmgs_core rmgs_sensors rmgs_map rmgs_bag embree TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
