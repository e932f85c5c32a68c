#include "service/frame_conversion.hpp"

#include <utility>

namespace rmgs::service {

mapping::MapperFrame to_mapper_frame(frontend::FrontendFrame&& f) {
  mapping::MapperFrame m;
  m.frame_id = f.frame_id;
  m.stamp = f.stamp;
  m.T_world_imu = f.T_world_imu;
  m.points.resize(f.points.size());
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const frontend::FramePoint& p = f.points[i];
    m.points[i].p = p.p_world;
    m.points[i].cov = p.cov_world;
    m.points[i].rgb = p.rgb;
    m.points[i].colored = p.colored;
  }
  m.width = f.width;
  m.height = f.height;
  m.rgb = std::move(f.rgb);
  m.depth = std::move(f.depth);
  m.held_out = f.held_out;
  if (!m.rgb.empty()) m.T_imu_camera = f.T_imu_camera;
  return m;
}

void move_to_world(const core::SE3& T, mapping::MapperFrame* f) {
  const Eigen::Matrix3d R = T.rotation().matrix();
  if (T.translation().isZero(0) && R.isIdentity(0)) return;
  f->T_world_imu = T * f->T_world_imu;
  for (map::WorldPoint& p : f->points) {
    p.p = T * p.p;
    p.cov = R * p.cov * R.transpose();
  }
}

}  // namespace rmgs::service
