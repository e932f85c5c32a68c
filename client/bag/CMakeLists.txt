# ROS1 bag reading and writing with Debian's librosbag (rosbag_storage).
file(GLOB RMGS_BAG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_bag
  SOURCES ${RMGS_BAG_SOURCES}
  PUBLIC rmgs_core rmgs_sensors
  PRIVATE opencv_core opencv_imgcodecs)  # rgbd_conversion: decoding the frames' PNGs

# Debian's rosbag pkg-config file requires pluginlib.pc, which is not shipped, so the ROS
# libraries are found by hand. They stay PRIVATE: no public header of ours includes ROS.
find_package(Boost REQUIRED)
set(RMGS_ROS_LIBS "")
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common roslz4 console_bridge)
  find_library(RMGS_ROS_${lib}_LIBRARY NAMES ${lib} REQUIRED)
  list(APPEND RMGS_ROS_LIBS ${RMGS_ROS_${lib}_LIBRARY})
endforeach()
find_path(RMGS_ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
# rosbag/bag.h includes <pluginlib/class_loader.hpp>. Debian ships the ROS 2 pluginlib,
# whose headers (and those of class_loader, rcpputils, rcutils, ament_index_cpp that it
# pulls in) are nested one level down, e.g. /usr/include/pluginlib/pluginlib/.
target_include_directories(rmgs_bag SYSTEM PRIVATE ${RMGS_ROSBAG_INCLUDE_DIR})
foreach(dir pluginlib class_loader rcpputils rcutils ament_index_cpp)
  target_include_directories(rmgs_bag SYSTEM PRIVATE /usr/include/${dir})
endforeach()
target_link_libraries(rmgs_bag PRIVATE ${RMGS_ROS_LIBS} Boost::headers)
