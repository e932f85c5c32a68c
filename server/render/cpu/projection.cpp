#include "render/cpu/projection.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "render/cpu/huge_pages.hpp"
#include "render/cpu/simd.hpp"
#include "render/cpu/spherical_harmonics.hpp"
#include "render/cpu/tile_binning.hpp"

namespace rmgs::render::cpu {

template <class T>
void ProjectedT<T>::resize(std::size_t n) {
  detail::reserve_huge(means2d, n);
  detail::reserve_huge(conics, n);
  detail::reserve_huge(depths, n);
  detail::reserve_huge(colors, n);
  detail::reserve_huge(color_clamped, n);
  detail::reserve_huge(opacities, n);
  detail::reserve_huge(radii, n);
  detail::reserve_huge(extents, n);
  means2d.assign(n, Vec2::Zero());
  conics.assign(n, {T(0), T(0), T(0)});
  depths.assign(n, T(0));
  colors.assign(n, {T(0), T(0), T(0)});
  color_clamped.assign(n, 0);
  extents.assign(n, {T(-1), T(-1), T(0)});
  opacities.assign(n, T(0));
  radii.assign(n, 0);
}

template <class T>
void ScreenGradsT<T>::resize(std::size_t n) {
  detail::reserve_huge(means2d, n);
  detail::reserve_huge(conics, n);
  detail::reserve_huge(depths, n);
  detail::reserve_huge(colors, n);
  detail::reserve_huge(opacities, n);
  means2d.assign(n, Eigen::Matrix<T, 2, 1>::Zero());
  conics.assign(n, {T(0), T(0), T(0)});
  depths.assign(n, T(0));
  colors.assign(n, {T(0), T(0), T(0)});
  opacities.assign(n, T(0));
}

template <class T>
ViewT<T>::ViewT(const Camera& cam)
    : R(cam.T_camera_world.rotation().matrix().cast<T>()),
      t(cam.T_camera_world.translation().cast<T>()),
      centre(
          (-(cam.T_camera_world.rotation().matrix().transpose() * cam.T_camera_world.translation()))
              .cast<T>()),
      fx(T(cam.fx)),
      fy(T(cam.fy)),
      cx(T(cam.cx)),
      cy(T(cam.cy)),
      near_m(T(cam.near_m)),
      far_m(T(cam.far_m)),
      lim_x(T(1.3 * 0.5 * cam.width / cam.fx)),
      lim_y(T(1.3 * 0.5 * cam.height / cam.fy)),
      width(cam.width),
      height(cam.height) {}

namespace {

template <class T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <class T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T>
using Mat23 = Eigen::Matrix<T, 2, 3>;

// Rotation matrix of a unit quaternion (w, x, y, z).
template <class T>
Mat3<T> quat_to_rot(const Eigen::Matrix<T, 4, 1>& q) {
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  Mat3<T> R;
  R << T(1) - T(2) * (y * y + z * z), T(2) * (x * y - w * z), T(2) * (x * z + w * y),
      T(2) * (x * y + w * z), T(1) - T(2) * (x * x + z * z), T(2) * (y * z - w * x),
      T(2) * (x * z - w * y), T(2) * (y * z + w * x), T(1) - T(2) * (x * x + y * y);
  return R;
}

// Everything of the EWA projection that the backward pass needs again.
template <class T>
struct Ewa {
  Vec3<T> p;                  // camera-frame mean
  Eigen::Matrix<T, 4, 1> qn;  // normalized quaternion
  T qnorm;
  Mat3<T> Rq;  // rotation of the Gaussian
  Vec3<T> s;   // scales
  Mat3<T> M;   // Rq diag(s)
  Mat3<T> Sc;  // camera-frame covariance
  Mat23<T> J;
  bool clamp_x, clamp_y;
  T a, b, c;  // 2D covariance including the low-pass term
};

template <class T>
Ewa<T> ewa(const map::GaussiansT<T>& g, std::size_t i, const ViewT<T>& V, const Vec3<T>& p) {
  Ewa<T> e;
  e.p = p;
  e.qnorm = g.rotations[i].norm();
  e.qn = g.rotations[i] / e.qnorm;
  e.Rq = quat_to_rot<T>(e.qn);
  e.s = g.log_scales[i].array().exp().matrix();
  e.M = e.Rq * e.s.asDiagonal();
  e.Sc = V.R * (e.M * e.M.transpose()) * V.R.transpose();
  const T z = p.z(), xz = p.x() / z, yz = p.y() / z;
  e.clamp_x = xz < -V.lim_x || xz > V.lim_x;
  e.clamp_y = yz < -V.lim_y || yz > V.lim_y;
  const T txz = std::clamp(xz, -V.lim_x, V.lim_x), tyz = std::clamp(yz, -V.lim_y, V.lim_y);
  e.J << V.fx / z, T(0), -V.fx * txz / z, T(0), V.fy / z, -V.fy * tyz / z;
  const Eigen::Matrix<T, 2, 2> S2 = e.J * e.Sc * e.J.transpose();
  e.a = S2(0, 0) + T(0.3);  // the 3DGS low-pass filter: at least ~one pixel wide
  e.b = S2(0, 1);
  e.c = S2(1, 1) + T(0.3);
  return e;
}

}  // namespace

#ifdef RMGS_RASTER_X86
#define RMGS_SIMD_KERNELS "render/cpu/projection_lanes.inl"
#define RMGS_SIMD_KERNELS_2 "render/cpu/projection_backward_lanes.inl"
#include "render/cpu/simd_targets.inl"
#undef RMGS_SIMD_KERNELS
#undef RMGS_SIMD_KERNELS_2

// Runs kernel(wide, i0) in parallel for every vector's worth of Gaussians [i0, i0 + lanes)
// of n, wide = whether the AVX-512 kernel is the one to call; false when the level is
// portable (nothing ran).
template <class Kernel>
bool for_gaussian_vectors(std::size_t n, Kernel&& kernel) {
  const SimdLevel level = simd_level();
  if (level == SimdLevel::kPortable || n == 0) return false;
  const bool wide = level == SimdLevel::kAvx512;
  const std::size_t lanes = wide ? 16 : 8, vectors = (n + lanes - 1) / lanes;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vectors, 64), [&](const auto& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v)
      kernel(wide, v * lanes);
  });
  return true;
}

// project() for float Gaussians with a vector kernel; false when the level is portable.
bool project_vectorized(const map::Gaussians& g, const Camera& cam, ProjectedT<float>& out) {
  const ViewT<float> V(cam);
  const int tiles_x = (cam.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (cam.height + kTileSize - 1) / kTileSize;
  return for_gaussian_vectors(g.size(), [&](bool wide, std::size_t i0) {
    if (wide)
      avx512::project_lanes(g, V, tiles_x, tiles_y, i0, out);
    else
      avx2::project_lanes(g, V, tiles_x, tiles_y, i0, out);
  });
}

// project_backward() for float Gaussians with a vector kernel; false when portable.
bool project_backward_vectorized(const map::Gaussians& g, const Camera& cam,
                                 const ProjectedT<float>& proj, const ScreenGradsT<float>& sg,
                                 GaussianGrads& out) {
  const ViewT<float> V(cam);
  return for_gaussian_vectors(g.size(), [&](bool wide, std::size_t i0) {
    if (wide)
      avx512::project_backward_lanes(g, V, proj, sg, i0, out);
    else
      avx2::project_backward_lanes(g, V, proj, sg, i0, out);
  });
}
#endif

template <class T>
std::array<T, 3> alpha_extent(T a, T b, T c, T opacity) {
  const T tau = std::log(T(255) * opacity);
  if (!(tau > T(0))) return {T(-1), T(-1), T(0)};
  const T min_power = -tau * T(1.0001) - T(1e-4);
  const T det = a * c - b * b;
  if (!(det > T(0)) || !(a > T(0)))
    return {T(1e30), T(1e30), min_power};  // not positive definite: no bound
  return {std::sqrt(T(2) * tau * c / det) * T(1.001) + T(0.01),
          std::sqrt(T(2) * tau * a / det) * T(1.001) + T(0.01), min_power};
}

template <class T>
void project(const map::GaussiansT<T>& g, const Camera& cam, ProjectedT<T>& out) {
  const std::size_t n = g.size();
  out.resize(n);
#ifdef RMGS_RASTER_X86
  if constexpr (std::is_same_v<T, float>)
    if (project_vectorized(g, cam, out)) return;
#endif
  const ViewT<T> V(cam);
  const int tiles_x = (cam.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (cam.height + kTileSize - 1) / kTileSize;
  const int K = g.sh_coeffs();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
    T Y[16];
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3<T> p = V.R * g.means[i] + V.t;
      if (!(p.z() >= V.near_m && p.z() <= V.far_m)) continue;
      if (!(g.rotations[i].squaredNorm() > T(0))) continue;
      const Ewa<T> e = ewa(g, i, V, p);
      const T det = e.a * e.c - e.b * e.b;
      if (!(det > T(0))) continue;
      const T mid = T(0.5) * (e.a + e.c);
      const T lambda = mid + std::sqrt(std::max(T(0.1), mid * mid - det));
      const T r_px = std::ceil(T(3) * std::sqrt(lambda));
      if (!(r_px > T(0))) continue;  // NaN from non-finite parameters
      // Capped so the int cannot overflow; any cap beyond the image covers the same tiles.
      const int radius = r_px < T(1 << 20) ? static_cast<int>(r_px) : (1 << 20);
      const T u = V.fx * p.x() / p.z() + V.cx, v = V.fy * p.y() / p.z() + V.cy;
      if (tile_rect(u, v, radius, tiles_x, tiles_y).empty()) continue;

      out.radii[i] = radius;
      out.means2d[i] = {u, v};
      out.conics[i] = {e.c / det, -e.b / det, e.a / det};
      out.depths[i] = p.z();
      out.opacities[i] = T(1) / (T(1) + std::exp(-g.opacity_logits[i]));
      const auto& cn = out.conics[i];
      out.extents[i] = alpha_extent(cn[0], cn[1], cn[2], out.opacities[i]);
      const Vec3<T> dir = (g.means[i] - V.centre).normalized();
      sh_basis<T>(g.sh_degree, dir, Y);
      const T* sh = g.sh_of(i);
      for (int ch = 0; ch < 3; ++ch) {
        T col = T(0.5);
        for (int k = 0; k < K; ++k)
          col += sh[k * 3 + ch] * Y[k];
        if (col < T(0)) {
          col = T(0);
          out.color_clamped[i] |= std::uint8_t(1u << ch);
        }
        out.colors[i][ch] = col;
      }
    }
  });
}

template <class T>
void project_backward(const map::GaussiansT<T>& g, const Camera& cam, const ProjectedT<T>& proj,
                      const ScreenGradsT<T>& sg, GaussianGradsT<T>& out) {
  const std::size_t n = g.size();
  // Every element is written below (culled Gaussians get zeros), so storage of the right
  // shape is reused as it is: no zero fill, and no fresh pages for the SH gradients (for
  // 300k Gaussians of degree 3 they are 57 MB, beyond what the allocator recycles).
  if (out.params.sh_degree != g.sh_degree || out.params.size() != n) {
    out.params = map::GaussiansT<T>(g.sh_degree);
    detail::reserve_huge(out.params.means, n);
    detail::reserve_huge(out.params.log_scales, n);
    detail::reserve_huge(out.params.rotations, n);
    detail::reserve_huge(out.params.opacity_logits, n);
    detail::reserve_huge(out.params.sh, n * std::size_t(g.sh_coeffs()) * 3);
    out.params.resize(n);
  }
  detail::reserve_huge(out.means2d, n);
  out.means2d = sg.means2d;
#ifdef RMGS_RASTER_X86
  if constexpr (std::is_same_v<T, float>)
    if (project_backward_vectorized(g, cam, proj, sg, out)) return;
#endif
  const ViewT<T> V(cam);
  const int K = g.sh_coeffs();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
    T Y[16], dY[48];
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (proj.radii[i] <= 0) {
        out.params.means[i].setZero();
        out.params.log_scales[i].setZero();
        out.params.rotations[i].setZero();
        out.params.opacity_logits[i] = T(0);
        std::fill_n(out.params.sh_of(i), 3 * K, T(0));
        continue;
      }
      const Vec3<T> p = V.R * g.means[i] + V.t;
      const Ewa<T> e = ewa(g, i, V, p);
      const T x = p.x(), y = p.y(), z = p.z(), iz = T(1) / z, iz2 = iz * iz;

      // Screen mean u = fx x/z + cx, v = fy y/z + cy; depth z.
      const T gu = sg.means2d[i].x(), gv = sg.means2d[i].y();
      Vec3<T> dp(gu * V.fx * iz, gv * V.fy * iz,
                 -(gu * V.fx * x + gv * V.fy * y) * iz2 + sg.depths[i]);

      // Conic = inverse(Σ2D): dL/dΣ2D = -C G C with G the (symmetric) conic gradient.
      const auto& cn = proj.conics[i];
      const auto& gc = sg.conics[i];
      Eigen::Matrix<T, 2, 2> C, G;
      C << cn[0], cn[1], cn[1], cn[2];
      G << gc[0], T(0.5) * gc[1], T(0.5) * gc[1], gc[2];
      const Eigen::Matrix<T, 2, 2> G2 = -C * G * C;

      // Σ2D = J Sc Jᵀ (+0.3 I).
      const Mat3<T> dSc = e.J.transpose() * G2 * e.J;
      const Mat23<T> dJ = T(2) * G2 * e.J * e.Sc;
      // J00 = fx/z, J11 = fy/z, J02 = -fx tx/z with tx = clamp(x/z) (constant when clamped).
      const T txz = std::clamp(x * iz, -V.lim_x, V.lim_x);
      const T tyz = std::clamp(y * iz, -V.lim_y, V.lim_y);
      if (!e.clamp_x) dp.x() += -V.fx * iz2 * dJ(0, 2);
      if (!e.clamp_y) dp.y() += -V.fy * iz2 * dJ(1, 2);
      dp.z() += -V.fx * iz2 * dJ(0, 0) - V.fy * iz2 * dJ(1, 1) +
                (e.clamp_x ? T(1) : T(2)) * V.fx * txz * iz2 * dJ(0, 2) +
                (e.clamp_y ? T(1) : T(2)) * V.fy * tyz * iz2 * dJ(1, 2);

      // Sc = W Σ Wᵀ, Σ = M Mᵀ, M = Rq diag(s).
      const Mat3<T> dSigma = V.R.transpose() * dSc * V.R;
      const Mat3<T> dM = T(2) * dSigma * e.M;
      Vec3<T> dls;
      for (int j = 0; j < 3; ++j)
        dls[j] = e.Rq.col(j).dot(dM.col(j)) * e.s[j];
      out.params.log_scales[i] = dls;
      const Mat3<T> Gr = dM * e.s.asDiagonal();
      const T w = e.qn[0], qx = e.qn[1], qy = e.qn[2], qz = e.qn[3];
      Eigen::Matrix<T, 4, 1> dq;
      dq[0] = T(2) * (-qz * Gr(0, 1) + qy * Gr(0, 2) + qz * Gr(1, 0) - qx * Gr(1, 2) -
                      qy * Gr(2, 0) + qx * Gr(2, 1));
      dq[1] = T(2) * (qy * Gr(0, 1) + qz * Gr(0, 2) + qy * Gr(1, 0) - T(2) * qx * Gr(1, 1) -
                      w * Gr(1, 2) + qz * Gr(2, 0) + w * Gr(2, 1) - T(2) * qx * Gr(2, 2));
      dq[2] = T(2) * (-T(2) * qy * Gr(0, 0) + qx * Gr(0, 1) + w * Gr(0, 2) + qx * Gr(1, 0) +
                      qz * Gr(1, 2) - w * Gr(2, 0) + qz * Gr(2, 1) - T(2) * qy * Gr(2, 2));
      dq[3] = T(2) * (-T(2) * qz * Gr(0, 0) - w * Gr(0, 1) + qx * Gr(0, 2) + w * Gr(1, 0) -
                      T(2) * qz * Gr(1, 1) + qy * Gr(1, 2) + qx * Gr(2, 0) + qy * Gr(2, 1));
      // Through q / |q|.
      out.params.rotations[i] = (dq - e.qn * e.qn.dot(dq)) / e.qnorm;

      Vec3<T> dmean = V.R.transpose() * dp;

      // Colour = max(SH(dir) + 0.5, 0), dir = (mean - centre) / |mean - centre|.
      const Vec3<T> d = g.means[i] - V.centre;
      const T dnorm = d.norm();
      const Vec3<T> dir = d / dnorm;
      sh_basis<T>(g.sh_degree, dir, Y, dY);
      T gcol[3];
      for (int ch = 0; ch < 3; ++ch)
        gcol[ch] = (proj.color_clamped[i] >> ch) & 1u ? T(0) : sg.colors[i][ch];
      const T* sh = g.sh_of(i);
      T* dsh = out.params.sh_of(i);
      Vec3<T> ddir = Vec3<T>::Zero();
      for (int k = 0; k < K; ++k) {
        T s = T(0);
        for (int ch = 0; ch < 3; ++ch) {
          dsh[k * 3 + ch] = gcol[ch] * Y[k];
          s += gcol[ch] * sh[k * 3 + ch];
        }
        ddir += s * Vec3<T>(dY[3 * k], dY[3 * k + 1], dY[3 * k + 2]);
      }
      dmean += (ddir - dir * dir.dot(ddir)) / dnorm;
      out.params.means[i] = dmean;

      const T o = proj.opacities[i];
      out.params.opacity_logits[i] = sg.opacities[i] * o * (T(1) - o);
    }
  });
}

template std::array<float, 3> alpha_extent<float>(float, float, float, float);
template std::array<double, 3> alpha_extent<double>(double, double, double, double);
template struct ProjectedT<float>;
template struct ProjectedT<double>;
template struct ScreenGradsT<float>;
template struct ScreenGradsT<double>;
template struct ViewT<float>;
template struct ViewT<double>;
template void project<float>(const map::GaussiansT<float>&, const Camera&, ProjectedT<float>&);
template void project<double>(const map::GaussiansT<double>&, const Camera&, ProjectedT<double>&);
template void project_backward<float>(const map::GaussiansT<float>&, const Camera&,
                                      const ProjectedT<float>&, const ScreenGradsT<float>&,
                                      GaussianGradsT<float>&);
template void project_backward<double>(const map::GaussiansT<double>&, const Camera&,
                                       const ProjectedT<double>&, const ScreenGradsT<double>&,
                                       GaussianGradsT<double>&);

}  // namespace rmgs::render::cpu
