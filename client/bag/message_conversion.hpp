// Conversion between ROS1 messages and sensors:: types (internal to rmgs_bag: includes ROS).
// Stamps: every packet stamp is the message header stamp (CustomMsg: timebase), in ns.
#pragma once

#include <ros/time.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <string>

#include "bag/livox_custom_msg.hpp"
#include "sensors/types.hpp"

namespace rmgs::bag::detail {

core::TimeNs to_ns(const ros::Time& t);
// Throws core::InputError for stamps a bag cannot hold (before 1 ns after the epoch).
ros::Time to_ros_time(core::TimeNs ns);

// Decoders throw core::InputError for a message that cannot be represented.
sensors::ImuSample imu_from_ros(const sensor_msgs::Imu& m, sensors::AccelUnit unit);
// stamp = timebase, or the header stamp when timebase is 0.
sensors::LidarScan scan_from_ros(const livox_ros_driver::CustomMsg& m);
sensors::LidarScan scan_from_ros(const sensor_msgs::PointCloud2& m, const std::string& time_field,
                                 const std::string& time_unit);
// rgb8, bgr8, mono8 (and 8UC1 as mono8); rows are repacked without padding.
sensors::CameraImage image_from_ros(const sensor_msgs::Image& m);
// Format strings as image_transport writes them ("jpeg", "bgr8; jpeg compressed bgr8", "png").
sensors::CameraImage image_from_ros(const sensor_msgs::CompressedImage& m);

// `target` is the dataset's accel unit: the sample is rescaled to it when both are known.
sensor_msgs::Imu imu_to_ros(const sensors::ImuSample& s, sensors::AccelUnit target,
                            std::uint32_t seq);
livox_ros_driver::CustomMsg scan_to_ros(const sensors::LidarScan& s, std::uint32_t seq);
// One row (height 1), little-endian, 24-byte points: x y z intensity (float32 at 0, 4, 8,
// 12), t (uint32 ns after the header stamp, Ouster's name, at 16), ring (uint16 at 20),
// tag (uint8 at 22); scan_from_ros with time field "auto" reads it back losslessly.
sensor_msgs::PointCloud2 pointcloud2_to_ros(const sensors::LidarScan& s, std::uint32_t seq);
sensor_msgs::CompressedImage compressed_to_ros(const sensors::CameraImage& s, std::uint32_t seq);
sensor_msgs::Image raw_to_ros(const sensors::CameraImage& s, std::uint32_t seq);

}  // namespace rmgs::bag::detail
