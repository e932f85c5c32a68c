// The per-Gaussian projection pass (EWA splatting, as in 3DGS) and its backward pass.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "map/gaussians.hpp"
#include "render/camera.hpp"
#include "render/images.hpp"

namespace rmgs::render::cpu {

// Per-Gaussian screen-space data; index i is Gaussian i of the input.
template <class T>
struct ProjectedT {
  using Vec2 = Eigen::Matrix<T, 2, 1>;
  std::vector<Vec2> means2d;             // pixels (u, v)
  std::vector<std::array<T, 3>> conics;  // inverse 2D covariance [[a b][b c]] as (a, b, c), 1/px²
  std::vector<T> depths;                 // camera z, metres
  std::vector<std::array<T, 3>> colors;  // max(SH(view dir) + 0.5, 0)
  std::vector<std::uint8_t> color_clamped;  // bit c set where channel c was clamped at 0
  std::vector<T> opacities;                 // sigmoid(logit)
  std::vector<int> radii;                   // ceil(3 sqrt(λmax)) pixels; 0 = culled
  // (ex, ey, min_power): half extents (px) of the box holding every pixel where
  // alpha >= 1/255 (ex < 0: none), and an exponent below which alpha < 1/255 for sure.
  std::vector<std::array<T, 3>> extents;

  std::size_t size() const { return means2d.size(); }
  void resize(std::size_t n);
};

// The alpha >= 1/255 region of a splat with conic (a, b, c) and opacity o, as stored in
// ProjectedT::extents. alpha >= 1/255 needs power >= -ln(255 o): inside the ellipse
// dᵀ C d <= 2 ln(255 o), whose extents are sqrt(2 ln(255 o) Σ_xx), sqrt(2 ln(255 o) Σ_yy)
// with Σ = C⁻¹. Skipping pixels outside it is exact; the slack absorbs rounding (and the
// finite-difference steps of the gradient tests).
template <class T>
std::array<T, 3> alpha_extent(T a, T b, T c, T opacity);

// The camera in the scalar type, with the derived quantities both passes use.
template <class T>
struct ViewT {
  Eigen::Matrix<T, 3, 3> R;  // rotation of T_camera_world
  Eigen::Matrix<T, 3, 1> t;
  Eigen::Matrix<T, 3, 1> centre;  // camera centre in the world frame
  T fx, fy, cx, cy, near_m, far_m;
  T lim_x, lim_y;  // 1.3 tan(fov/2): clamp of x/z, y/z in the EWA Jacobian, as in 3DGS
  int width, height;
  explicit ViewT(const Camera& cam);
};

// dL/d(screen-space quantities), per Gaussian.
template <class T>
struct ScreenGradsT {
  std::vector<Eigen::Matrix<T, 2, 1>> means2d;
  std::vector<std::array<T, 3>> conics;  // w.r.t. (a, b, c) as used in the power
  std::vector<T> depths;                 // through the depth image only
  std::vector<std::array<T, 3>> colors;  // w.r.t. the clamped colour
  std::vector<T> opacities;
  void resize(std::size_t n);
};

// Projects every Gaussian. Culled (radius 0): camera z outside [near, far], a degenerate
// 2D covariance, or a screen box (mean ± radius) that touches no tile.
template <class T>
void project(const map::GaussiansT<T>& g, const Camera& cam, ProjectedT<T>& out);

// Chains screen-space gradients back to the parameters, into out.params (overwritten;
// its storage is reused when it already has g's size and SH degree); out.means2d
// receives sg.means2d.
template <class T>
void project_backward(const map::GaussiansT<T>& g, const Camera& cam, const ProjectedT<T>& proj,
                      const ScreenGradsT<T>& sg, GaussianGradsT<T>& out);

}  // namespace rmgs::render::cpu
