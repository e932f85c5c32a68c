// Host-side pieces of the GPU rasterizer: the float camera block and device map arrays.
#include "cuda/rasterizer.hpp"

#include "render/camera.hpp"

namespace rmgs::cuda {

ViewParams make_view(const render::Camera& cam) {
  cam.check();
  // As render::cpu::ViewT: derived in double, then rounded once to float.
  const Eigen::Matrix3d R = cam.T_camera_world.rotation().matrix();
  const Eigen::Vector3d t = cam.T_camera_world.translation();
  const Eigen::Vector3d centre = -(R.transpose() * t);
  ViewParams v{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      v.R[3 * r + c] = float(R(r, c));
    v.t[r] = float(t[r]);
    v.centre[r] = float(centre[r]);
  }
  v.fx = float(cam.fx);
  v.fy = float(cam.fy);
  v.cx = float(cam.cx);
  v.cy = float(cam.cy);
  v.near_m = float(cam.near_m);
  v.far_m = float(cam.far_m);
  v.lim_x = float(1.3 * 0.5 * cam.width / cam.fx);
  v.lim_y = float(1.3 * 0.5 * cam.height / cam.fy);
  v.width = cam.width;
  v.height = cam.height;
  v.tiles_x = (cam.width + kTileSize - 1) / kTileSize;
  v.tiles_y = (cam.height + kTileSize - 1) / kTileSize;
  return v;
}

void DeviceGaussians::resize(std::size_t count, bool keep) {
  const std::size_t k3 = std::size_t(sh_coeffs()) * 3;
  if (keep) {
    means.grow_keep(3 * count);
    log_scales.grow_keep(3 * count);
    rotations.grow_keep(4 * count);
    opacity.grow_keep(count);
    sh.grow_keep(k3 * count);
  } else {
    means.resize(3 * count);
    log_scales.resize(3 * count);
    rotations.resize(4 * count);
    opacity.resize(count);
    sh.resize(k3 * count);
  }
  n = count;
}

void DeviceGaussians::zero() {
  means.zero();
  log_scales.zero();
  rotations.zero();
  opacity.zero();
  sh.zero();
}

}  // namespace rmgs::cuda
