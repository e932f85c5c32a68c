// Conversion of an RGB-D frame folder (3DMatch / 7-Scenes layout) into a ROS1 bag plus the
// configs that rmgs-map and rmgs-odometry read, so that real RGB-D data can drive the
// mapping back-end with given poses (`rmgs-map BAG --poses groundtruth.tum`).
//
// Input layout:
//   DIR/frame-NNNNNN.color.png   8-bit RGB (or RGBA: alpha dropped)
//   DIR/frame-NNNNNN.depth.png   16-bit depth, `depth_scale` units per metre; 0 and 65535
//                                (7-Scenes' mark for invalid pixels) are no depth
//   DIR/frame-NNNNNN.pose.txt    4x4 camera-to-world (T_world_camera), row-major
//   camera-intrinsics.txt        3x3 K, in DIR or its parent (3DMatch: beside seq-XX/)
// DIR may also be a dataset root holding exactly one seq-*/ folder with the frames.
// Frames are those matching frame-<digits>.color.png, sorted by number; frame i (0-based,
// in that order) is stamped start_ns + i / rate_hz.
//
// Output (in out_dir):
//   rgbd.bag          /rgbd/points (sensor_msgs/PointCloud2, camera frame C: x right, y down,
//                     z forward, metres; fields x y z intensity t ring tag, t = 0 ns, intensity
//                     = the pixel's luma 0..255) and /rgbd/image (sensor_msgs/Image rgb8), one
//                     of each per frame at the same stamp; no IMU topic
//   dataset.yaml      lidar + camera sections, no imu section; `evaluation: {held_out_stamps:
//                     held_out.txt}` when frames are held out
//   sensors.yaml      pinhole K, zero distortion; T_imu_lidar = T_imu_camera = identity (the
//                     "IMU" body is the camera); IMU noise placeholders (there is no IMU)
//   groundtruth.tum   T_world_imu = T_world_camera per frame
//   held_out.txt      stamps (ns, one per line) of the held-out frames (empty without any)
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bag/bag_writer.hpp"
#include "core/se3.hpp"
#include "core/time.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::bag {

struct RgbdConversionOptions {
  core::TimeNs start_ns = 1700000000000000000;  // stamp of the first frame (2023-11-14)
  double rate_hz = 10.0;                        // frame rate the stamps are spaced at
  double depth_scale = 1000.0;                  // depth units per metre (3DMatch, Kinect: mm)
  int stride = 1;                               // back-project every stride-th pixel per axis
  double max_depth_m = 0;                       // drop points farther than this; 0: keep all
  std::vector<int> held_out;                    // frame numbers (NNNNNN) held out for evaluation
  std::string intrinsics_path;                  // empty: camera-intrinsics.txt in DIR or DIR/..
  std::string points_topic = "/rgbd/points";
  std::string image_topic = "/rgbd/image";
  BagCompression compression = BagCompression::kLz4;
};

struct RgbdFrameFiles {
  int number = 0;  // NNNNNN of the file names
  std::string color, depth, pose;
};

struct RgbdConversionResult {
  std::string frames_dir, intrinsics_path;
  std::string bag_path, dataset_path, sensors_path, groundtruth_path, held_out_path;
  std::uint32_t width = 0, height = 0;
  std::vector<int> frame_numbers;
  std::vector<core::TimeNs> stamps;
  std::vector<std::size_t> points_per_frame;
  std::vector<core::TimeNs> held_out_stamps;
  std::size_t total_points() const;
};

// The frames of `dir` (see above), sorted by number. Throws core::InputError when the folder
// is missing, holds no frames, or a frame lacks its depth or pose file (naming the file).
std::vector<RgbdFrameFiles> find_rgbd_frames(const std::string& dir);

// The folder find_rgbd_frames reads: `dir` itself, or its only seq-*/ sub-folder with frames.
std::string resolve_rgbd_frames_dir(const std::string& dir);

// Reads a 3x3 K (9 numbers, whitespace separated) into width/height-less intrinsics. Throws
// core::InputError naming the file for a missing file, a wrong count, non-finite values,
// fx or fy <= 0, non-zero skew, or a last row that is not 0 0 1.
sensors::CameraIntrinsics read_rgbd_intrinsics(const std::string& path);

// Reads a 4x4 camera-to-world matrix (16 numbers). Throws core::InputError naming the file
// for a missing file, a wrong count, non-finite values, a last row that is not 0 0 0 1, or a
// rotation block that is not a rotation (|R Rᵀ - I| > 1e-3 or det R <= 0).
core::SE3 read_rgbd_pose(const std::string& path);

// The sensor config written as sensors.yaml (also usable in code).
sensors::SensorConfig rgbd_sensor_config(const sensors::CameraIntrinsics& K);

// Validates every input before writing anything, then writes the files listed above
// (creating out_dir). Throws core::InputError naming the file or option at fault.
RgbdConversionResult convert_rgbd_folder(const std::string& dir, const std::string& out_dir,
                                         const RgbdConversionOptions& options = {});

}  // namespace rmgs::bag
