#include "mapping/sky_shell.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace rmgs::mapping {

void SkyShellConfig::check() const {
  const auto fail = [](const char* what) {
    throw std::invalid_argument(std::string("SkyShellConfig: ") + what);
  };
  if (!(radius_m >= 1 && radius_m <= 1e5)) fail("radius_m must be in [1, 1e5]");
  if (stride_px < 1 || stride_px > 64) fail("stride_px must be in [1, 64]");
  if (clear_radius_px < 0 || clear_radius_px > 64) fail("clear_radius_px must be in [0, 64]");
  if (!(opacity >= 0.01 && opacity <= 0.999)) fail("opacity must be in [0.01, 0.999]");
  if (!(size_factor >= 0.1 && size_factor <= 4)) fail("size_factor must be in [0.1, 4]");
}

SkyShellConfig parse_sky_shell_config(const core::ConfigNode& s) {
  SkyShellConfig c;
  c.enabled = s.get_or<bool>("enabled", c.enabled);
  c.radius_m = s.get_in_range<double>("radius_m", c.radius_m, 1.0, 1e5);
  c.stride_px = s.get_in_range<int>("stride_px", c.stride_px, 1, 64);
  c.clear_radius_px = s.get_in_range<int>("clear_radius_px", c.clear_radius_px, 0, 64);
  c.opacity = s.get_in_range<double>("opacity", c.opacity, 0.01, 0.999);
  c.size_factor = s.get_in_range<double>("size_factor", c.size_factor, 0.1, 4.0);
  s.check_no_unknown_keys();
  return c;
}

double sky_spacing_m(const SkyShellConfig& c, const CameraIntrinsics& in) {
  return c.radius_m * c.stride_px / (0.5 * (in.fx + in.fy));
}

map::Gaussians sky_gaussians(const map::Keyframe& k, const CameraIntrinsics& in,
                             const SkyShellConfig& c, int sh_degree, ProximityIndex& shell) {
  map::Gaussians out(sh_degree);
  if (!c.enabled || !k.has_depth()) return out;
  const int w = k.width, h = k.height, r = c.clear_radius_px;
  // Pixels within r of a return (a square neighbourhood: separable, and the scan's gaps are
  // not round anyway): running maximum along rows, then columns.
  std::vector<std::uint8_t> ret(k.pixels()), near(k.pixels(), 0);
  for (std::size_t i = 0; i < ret.size(); ++i)
    ret[i] = k.depth[i] > 0.f;
  std::vector<std::uint8_t> rows(k.pixels(), 0);
  for (int y = 0; y < h; ++y) {
    int last = -1000000;
    for (int x = 0; x < w; ++x) {
      if (ret[std::size_t(y) * w + x]) last = x;
      if (x - last <= r) rows[std::size_t(y) * w + x] = 1;
    }
    last = 1000000;
    for (int x = w - 1; x >= 0; --x) {
      if (ret[std::size_t(y) * w + x]) last = x;
      if (last - x <= r) rows[std::size_t(y) * w + x] = 1;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -1000000;
    for (int y = 0; y < h; ++y) {
      if (rows[std::size_t(y) * w + x]) last = y;
      if (y - last <= r) near[std::size_t(y) * w + x] = 1;
    }
    last = 1000000;
    for (int y = h - 1; y >= 0; --y) {
      if (rows[std::size_t(y) * w + x]) last = y;
      if (last - y <= r) near[std::size_t(y) * w + x] = 1;
    }
  }
  const double f = 0.5 * (in.fx + in.fy);
  const float log_s = float(std::log(c.size_factor * c.radius_m * c.stride_px / f));
  const float logit = float(std::log(c.opacity / (1.0 - c.opacity)));
  const core::SE3& T = k.T_world_camera;
  const Eigen::Vector3d centre = T.translation();
  const int coeffs = map::sh_coeffs_for_degree(sh_degree);
  std::vector<float> sh(std::size_t(coeffs) * 3, 0.f);
  for (int y = c.stride_px / 2; y < h; y += c.stride_px)
    for (int x = c.stride_px / 2; x < w; x += c.stride_px) {
      const std::size_t i = std::size_t(y) * w + x;
      if (near[i]) continue;
      const Eigen::Vector3d ray((x - in.cx) / in.fx, (y - in.cy) / in.fy, 1.0);
      const Eigen::Vector3d p = centre + T.rotation() * ray.normalized() * c.radius_m;
      const Eigen::Vector3f pf = p.cast<float>();
      // Only earlier keyframes' shell counts: this keyframe's own samples are a stride apart
      // in the image, which on the shell is always a little less than the spacing (chord <
      // arc < tangent-plane step), so checking them would drop every other sample.
      if (shell.has_neighbor(pf)) continue;
      for (int ch = 0; ch < 3; ++ch)
        sh[std::size_t(ch)] = float((k.rgb[3 * i + ch] / 255.0 - 0.5) / map::kShC0);
      out.push_back(pf, Eigen::Vector3f::Constant(log_s), Eigen::Vector4f(1, 0, 0, 0), logit, sh);
    }
  shell.insert(out);
  return out;
}

}  // namespace rmgs::mapping
