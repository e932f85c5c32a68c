// The output side of an update, shared by the Estimator and the PosedFrameBuilder: a
// frame's points (the downsampled scan placed in W) and its camera image, LiDAR depth image
// and point colours. Frames and units per DESIGN.md §4.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "frontend/frontend_frame.hpp"
#include "frontend/lidar/voxel_map.hpp"
#include "frontend/lio/lio_update.hpp"
#include "sensors/sensor_config.hpp"

namespace rmgs::frontend {

// Sets f.points from `world` (positions and world covariances, world_voxel_points of
// `scan`) with the intensities of `scan`; returns the positions, parallel to f.points.
std::vector<core::Vec3> set_frame_points(FrontendFrame& f, const LioScan& scan,
                                         const std::vector<VoxelPoint>& world);

// Attaches the undistorted RGB8 image and the depth image (camera z per pixel, `depth` as
// depth_image gives it), sets f.T_imu_camera, and colours f.points (`points_world`, parallel
// to them) as seen from the camera at f.T_world_imu · T_imu_camera; a point farther than
// occlusion_m behind the depth image's return at its pixel keeps no colour.
void attach_frame_image(FrontendFrame& f, const cv::Mat& rgb, std::vector<float> depth,
                        const std::vector<core::Vec3>& points_world, bool held_out,
                        const sensors::CameraIntrinsics& camera, const core::SE3& T_imu_camera,
                        double occlusion_m);

}  // namespace rmgs::frontend
