// Per-Gaussian EWA projection and its backward pass: one thread per Gaussian, the math of
// render/cpu/projection.cpp line by line (same culling rules, same clamped Jacobian, same
// order of the products where it matters), so the two backends agree to float rounding.
#include <cuda_runtime.h>

#include "cuda/device_math.cuh"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {
namespace {

using detail::kThreads;

// What the forward and backward passes both derive per Gaussian (render::cpu::Ewa).
struct Ewa {
  float p[3];   // camera-frame mean
  float qn[4];  // normalized quaternion
  float qnorm;
  float Rq[9];  // rotation of the Gaussian
  float s[3];   // scales
  float M[9];   // Rq diag(s)
  float Sc[9];  // camera-frame covariance
  float J[6];   // 2x3 row-major
  bool clamp_x, clamp_y;
  float txz, tyz;  // clamped x/z, y/z
  float a, b, c;   // 2D covariance with the low-pass term
};

__device__ void ewa(const float* __restrict__ rotation, const float* __restrict__ log_scale,
                    const ViewParams& V, const float p[3], Ewa& e) {
  for (int k = 0; k < 3; ++k)
    e.p[k] = p[k];
  const float q0 = rotation[0], q1 = rotation[1], q2 = rotation[2], q3 = rotation[3];
  e.qnorm = sqrtf(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
  e.qn[0] = q0 / e.qnorm;
  e.qn[1] = q1 / e.qnorm;
  e.qn[2] = q2 / e.qnorm;
  e.qn[3] = q3 / e.qnorm;
  detail::quat_to_rot(e.qn[0], e.qn[1], e.qn[2], e.qn[3], e.Rq);
  for (int k = 0; k < 3; ++k)
    e.s[k] = expf(log_scale[k]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      e.M[3 * r + c] = e.Rq[3 * r + c] * e.s[c];
  float Sigma[9], RS[9];
  detail::mul33t(e.M, e.M, Sigma);  // M Mᵀ
  detail::mul33(V.R, Sigma, RS);
  detail::mul33t(RS, V.R, e.Sc);  // R Σ Rᵀ
  const float z = p[2], xz = p[0] / z, yz = p[1] / z;
  e.clamp_x = xz < -V.lim_x || xz > V.lim_x;
  e.clamp_y = yz < -V.lim_y || yz > V.lim_y;
  e.txz = fminf(fmaxf(xz, -V.lim_x), V.lim_x);
  e.tyz = fminf(fmaxf(yz, -V.lim_y), V.lim_y);
  e.J[0] = V.fx / z;
  e.J[1] = 0.f;
  e.J[2] = -V.fx * e.txz / z;
  e.J[3] = 0.f;
  e.J[4] = V.fy / z;
  e.J[5] = -V.fy * e.tyz / z;
  float JS[6];  // J Sc
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c)
      JS[3 * r + c] =
          e.J[3 * r] * e.Sc[c] + e.J[3 * r + 1] * e.Sc[3 + c] + e.J[3 * r + 2] * e.Sc[6 + c];
  const auto s2 = [&](int r, int c) {
    return JS[3 * r] * e.J[3 * c] + JS[3 * r + 1] * e.J[3 * c + 1] + JS[3 * r + 2] * e.J[3 * c + 2];
  };
  e.a = s2(0, 0) + 0.3f;  // the 3DGS low-pass filter: at least ~one pixel wide
  e.b = s2(0, 1);
  e.c = s2(1, 1) + 0.3f;
}

__device__ void camera_point(const ViewParams& V, const float* m, float p[3]) {
  for (int r = 0; r < 3; ++r)
    p[r] = V.R[3 * r] * m[0] + V.R[3 * r + 1] * m[1] + V.R[3 * r + 2] * m[2] + V.t[r];
}

struct ProjectArgs {
  const float *means, *log_scales, *rotations, *opacity, *sh;
  int sh_degree, K;
  std::size_t n;
  float *means2d, *conics, *depths, *colors, *opacities;
  std::uint8_t* clamped;
  std::int32_t* radii;
  std::uint32_t* tiles_touched;
};

__global__ void project_kernel(const ProjectArgs a, const ViewParams V) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= a.n) return;
  a.radii[i] = 0;
  a.tiles_touched[i] = 0;
  a.clamped[i] = 0;
  const float* m = a.means + 3 * i;
  float p[3];
  camera_point(V, m, p);
  if (!(p[2] >= V.near_m && p[2] <= V.far_m)) return;
  const float* q = a.rotations + 4 * i;
  if (!(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] > 0.f)) return;
  Ewa e;
  ewa(q, a.log_scales + 3 * i, V, p, e);
  const float det = e.a * e.c - e.b * e.b;
  if (!(det > 0.f)) return;
  const float mid = 0.5f * (e.a + e.c);
  const float lambda = mid + sqrtf(fmaxf(0.1f, mid * mid - det));
  const float r_px = ceilf(3.f * sqrtf(lambda));
  if (!(r_px > 0.f)) return;  // NaN from non-finite parameters
  const int radius = r_px < float(1 << 20) ? static_cast<int>(r_px) : (1 << 20);
  const float u = V.fx * p[0] / p[2] + V.cx, v = V.fy * p[1] / p[2] + V.cy;
  const detail::TileRect rect = detail::tile_rect(u, v, radius, V.tiles_x, V.tiles_y);
  if (rect.empty()) return;

  a.radii[i] = radius;
  a.tiles_touched[i] = static_cast<std::uint32_t>(rect.count());
  a.means2d[2 * i] = u;
  a.means2d[2 * i + 1] = v;
  a.conics[3 * i] = e.c / det;
  a.conics[3 * i + 1] = -e.b / det;
  a.conics[3 * i + 2] = e.a / det;
  a.depths[i] = p[2];
  a.opacities[i] = 1.f / (1.f + expf(-a.opacity[i]));
  const float d[3] = {m[0] - V.centre[0], m[1] - V.centre[1], m[2] - V.centre[2]};
  const float dn = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  float Y[16];
  detail::sh_basis(a.sh_degree, d[0] / dn, d[1] / dn, d[2] / dn, Y);
  const float* sh = a.sh + i * std::size_t(a.K) * 3;
  std::uint8_t clamped = 0;
  for (int ch = 0; ch < 3; ++ch) {
    float col = 0.5f;
    for (int k = 0; k < a.K; ++k)
      col += sh[k * 3 + ch] * Y[k];
    if (col < 0.f) {
      col = 0.f;
      clamped |= std::uint8_t(1u << ch);
    }
    a.colors[3 * i + ch] = col;
  }
  a.clamped[i] = clamped;
}

struct ProjectBackArgs {
  const float *means, *log_scales, *rotations, *sh;
  int sh_degree, K;
  std::size_t n;
  const float *conics, *opacities;
  const std::uint8_t* clamped;
  const std::int32_t* radii;
  const float* sg;  // n * kNumScreenGrads
  float *g_means, *g_log_scales, *g_rotations, *g_opacity, *g_sh, *g_means2d;
};

__global__ void project_backward_kernel(const ProjectBackArgs a, const ViewParams V) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= a.n || a.radii[i] <= 0) return;
  const float* sg = a.sg + i * kNumScreenGrads;
  const float* m = a.means + 3 * i;
  float p[3];
  camera_point(V, m, p);
  Ewa e;
  ewa(a.rotations + 4 * i, a.log_scales + 3 * i, V, p, e);
  const float x = p[0], y = p[1], z = p[2], iz = 1.f / z, iz2 = iz * iz;

  // Screen mean u = fx x/z + cx, v = fy y/z + cy; depth z.
  const float gu = sg[kGMx], gv = sg[kGMy];
  if (a.g_means2d) {
    a.g_means2d[2 * i] += gu;
    a.g_means2d[2 * i + 1] += gv;
  }
  float dp[3] = {gu * V.fx * iz, gv * V.fy * iz, -(gu * V.fx * x + gv * V.fy * y) * iz2 + sg[kGZ]};

  // Conic = inverse(Σ2D): dL/dΣ2D = -C G C with G the symmetric conic gradient.
  const float* cn = a.conics + 3 * i;
  const float C[4] = {cn[0], cn[1], cn[1], cn[2]};
  const float G[4] = {sg[kGCa], 0.5f * sg[kGCb], 0.5f * sg[kGCb], sg[kGCc]};
  float CG[4], G2[4];
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c)
      CG[2 * r + c] = C[2 * r] * G[c] + C[2 * r + 1] * G[2 + c];
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c)
      G2[2 * r + c] = -(CG[2 * r] * C[c] + CG[2 * r + 1] * C[2 + c]);

  // Σ2D = J Sc Jᵀ (+0.3 I): dSc = Jᵀ G2 J, dJ = 2 G2 J Sc.
  float G2J[6];  // 2x3
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c)
      G2J[3 * r + c] = G2[2 * r] * e.J[c] + G2[2 * r + 1] * e.J[3 + c];
  float dSc[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      dSc[3 * r + c] = e.J[r] * G2J[c] + e.J[3 + r] * G2J[3 + c];
  float dJ[6];
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c)
      dJ[3 * r + c] = 2.f * (G2J[3 * r] * e.Sc[c] + G2J[3 * r + 1] * e.Sc[3 + c] +
                             G2J[3 * r + 2] * e.Sc[6 + c]);
  // J00 = fx/z, J11 = fy/z, J02 = -fx tx/z with tx = clamp(x/z) (constant when clamped).
  if (!e.clamp_x) dp[0] += -V.fx * iz2 * dJ[2];
  if (!e.clamp_y) dp[1] += -V.fy * iz2 * dJ[5];
  dp[2] += -V.fx * iz2 * dJ[0] - V.fy * iz2 * dJ[4] +
           (e.clamp_x ? 1.f : 2.f) * V.fx * e.txz * iz2 * dJ[2] +
           (e.clamp_y ? 1.f : 2.f) * V.fy * e.tyz * iz2 * dJ[5];

  // Sc = W Σ Wᵀ, Σ = M Mᵀ, M = Rq diag(s).
  float tmp[9], dSigma[9], dM[9];
  detail::mult33(V.R, dSc, tmp);    // Rᵀ dSc
  detail::mul33(tmp, V.R, dSigma);  // Rᵀ dSc R
  detail::mul33(dSigma, e.M, dM);
  for (int k = 0; k < 9; ++k)
    dM[k] *= 2.f;
  float* gls = a.g_log_scales + 3 * i;
  for (int j = 0; j < 3; ++j)
    gls[j] += (e.Rq[j] * dM[j] + e.Rq[3 + j] * dM[3 + j] + e.Rq[6 + j] * dM[6 + j]) * e.s[j];
  float Gr[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      Gr[3 * r + c] = dM[3 * r + c] * e.s[c];
  const auto g = [&](int r, int c) { return Gr[3 * r + c]; };
  const float w = e.qn[0], qx = e.qn[1], qy = e.qn[2], qz = e.qn[3];
  float dq[4];
  dq[0] = 2.f * (-qz * g(0, 1) + qy * g(0, 2) + qz * g(1, 0) - qx * g(1, 2) - qy * g(2, 0) +
                 qx * g(2, 1));
  dq[1] = 2.f * (qy * g(0, 1) + qz * g(0, 2) + qy * g(1, 0) - 2.f * qx * g(1, 1) - w * g(1, 2) +
                 qz * g(2, 0) + w * g(2, 1) - 2.f * qx * g(2, 2));
  dq[2] = 2.f * (-2.f * qy * g(0, 0) + qx * g(0, 1) + w * g(0, 2) + qx * g(1, 0) + qz * g(1, 2) -
                 w * g(2, 0) + qz * g(2, 1) - 2.f * qy * g(2, 2));
  dq[3] = 2.f * (-2.f * qz * g(0, 0) - w * g(0, 1) + qx * g(0, 2) + w * g(1, 0) -
                 2.f * qz * g(1, 1) + qy * g(1, 2) + qx * g(2, 0) + qy * g(2, 1));
  // Through q / |q|.
  const float qd = e.qn[0] * dq[0] + e.qn[1] * dq[1] + e.qn[2] * dq[2] + e.qn[3] * dq[3];
  float* grot = a.g_rotations + 4 * i;
  for (int k = 0; k < 4; ++k)
    grot[k] += (dq[k] - e.qn[k] * qd) / e.qnorm;

  float dmean[3];
  for (int c = 0; c < 3; ++c)
    dmean[c] = V.R[c] * dp[0] + V.R[3 + c] * dp[1] + V.R[6 + c] * dp[2];  // Rᵀ dp

  // Colour = max(SH(dir) + 0.5, 0), dir = (mean - centre) / |mean - centre|.
  const float d[3] = {m[0] - V.centre[0], m[1] - V.centre[1], m[2] - V.centre[2]};
  const float dnorm = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const float dir[3] = {d[0] / dnorm, d[1] / dnorm, d[2] / dnorm};
  float Y[16], dY[48];
  detail::sh_basis(a.sh_degree, dir[0], dir[1], dir[2], Y, dY);
  const std::uint8_t cl = a.clamped[i];
  float gcol[3];
  for (int ch = 0; ch < 3; ++ch)
    gcol[ch] = (cl >> ch) & 1u ? 0.f : sg[kGR + ch];
  const float* sh = a.sh + i * std::size_t(a.K) * 3;
  float* dsh = a.g_sh + i * std::size_t(a.K) * 3;
  float ddir[3] = {0.f, 0.f, 0.f};
  for (int k = 0; k < a.K; ++k) {
    float s = 0.f;
    for (int ch = 0; ch < 3; ++ch) {
      dsh[k * 3 + ch] += gcol[ch] * Y[k];
      s += gcol[ch] * sh[k * 3 + ch];
    }
    for (int c = 0; c < 3; ++c)
      ddir[c] += s * dY[3 * k + c];
  }
  const float dd = dir[0] * ddir[0] + dir[1] * ddir[1] + dir[2] * ddir[2];
  float* gm = a.g_means + 3 * i;
  for (int c = 0; c < 3; ++c)
    gm[c] += dmean[c] + (ddir[c] - dir[c] * dd) / dnorm;

  const float o = a.opacities[i];
  a.g_opacity[i] += sg[kGOpacity] * o * (1.f - o);
}

}  // namespace

void project(const DeviceGaussians& g, const ViewParams& view, ProjectedDevice& out) {
  const std::size_t n = g.n;
  out.means2d.resize(2 * n);
  out.conics.resize(3 * n);
  out.depths.resize(n);
  out.colors.resize(3 * n);
  out.opacities.resize(n);
  out.clamped.resize(n);
  out.radii.resize(n);
  out.tiles_touched.resize(n);
  if (n == 0) return;
  ProjectArgs a{
      g.means.data(),       g.log_scales.data(), g.rotations.data(), g.opacity.data(),
      g.sh.data(),          g.sh_degree,         g.sh_coeffs(),      n,
      out.means2d.data(),   out.conics.data(),   out.depths.data(),  out.colors.data(),
      out.opacities.data(), out.clamped.data(),  out.radii.data(),   out.tiles_touched.data()};
  RMGS_LAUNCH(project_kernel, detail::blocks_for(n), kThreads)(a, view);
  RMGS_CUDA_CHECK_LAUNCH();
}

void project_backward(const DeviceGaussians& g, const ViewParams& view, const ProjectedDevice& proj,
                      const float* screen_grads, DeviceGaussians& grads, float* means2d) {
  const std::size_t n = g.n;
  if (n == 0) return;
  ProjectBackArgs a{g.means.data(),
                    g.log_scales.data(),
                    g.rotations.data(),
                    g.sh.data(),
                    g.sh_degree,
                    g.sh_coeffs(),
                    n,
                    proj.conics.data(),
                    proj.opacities.data(),
                    proj.clamped.data(),
                    proj.radii.data(),
                    screen_grads,
                    grads.means.data(),
                    grads.log_scales.data(),
                    grads.rotations.data(),
                    grads.opacity.data(),
                    grads.sh.data(),
                    means2d};
  RMGS_LAUNCH(project_backward_kernel, detail::blocks_for(n), kThreads)(a, view);
  RMGS_CUDA_CHECK_LAUNCH();
}

}  // namespace rmgs::cuda
