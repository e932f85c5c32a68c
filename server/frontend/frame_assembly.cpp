#include "frontend/frame_assembly.hpp"

#include <array>
#include <cstdint>

#include "frontend/camera_image.hpp"

namespace rmgs::frontend {

std::vector<core::Vec3> set_frame_points(FrontendFrame& f, const LioScan& scan,
                                         const std::vector<VoxelPoint>& world) {
  f.points.resize(world.size());
  std::vector<core::Vec3> out(world.size());
  for (std::size_t i = 0; i < world.size(); ++i) {
    f.points[i].p_world = out[i] = world[i].p;
    f.points[i].cov_world = world[i].cov;
    f.points[i].intensity = i < scan.intensity.size() ? scan.intensity[i] : 0.f;
  }
  return out;
}

void attach_frame_image(FrontendFrame& f, const cv::Mat& rgb, std::vector<float> depth,
                        const std::vector<core::Vec3>& points_world, bool held_out,
                        const sensors::CameraIntrinsics& camera, const core::SE3& T_imu_camera,
                        double occlusion_m) {
  f.width = rgb.cols;
  f.height = rgb.rows;
  f.rgb.assign(rgb.data, rgb.data + std::size_t(rgb.cols) * rgb.rows * 3);
  f.depth = std::move(depth);
  f.held_out = held_out;
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::vector<std::uint8_t> colored;
  f.T_imu_camera = T_imu_camera;
  const core::SE3 T_cw = (f.T_world_imu * T_imu_camera).inverse();
  color_points(rgb, camera, T_cw, points_world, f.depth, occlusion_m, &colors, &colored);
  for (std::size_t i = 0; i < points_world.size(); ++i) {
    f.points[i].rgb = colors[i];
    f.points[i].colored = colored[i] != 0;
  }
}

}  // namespace rmgs::frontend
