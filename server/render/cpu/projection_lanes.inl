// Internal to projection.cpp: the float projection of kLanes Gaussians at a time, for the
// instruction set of the namespace that includes it (simd.hpp says how; the including namespace
// declares F, I and kLanes and includes simd_ops.inl first). The same math as project<float>'s
// scalar loop, lane-wise, so results agree to rounding. No include guard: included once per set.

// Projects Gaussians [i0, min(i0 + kLanes, n)) into `out` (already sized, culled entries
// zero), as project() does one by one.
void project_lanes(const map::Gaussians& g, const ViewT<float>& V, int tiles_x, int tiles_y,
                   std::size_t i0, ProjectedT<float>& out) {
  const std::size_t n = g.size();
  const int K = g.sh_coeffs();
  // Array-of-structs in, one row per field out: lanes past n repeat the last Gaussian.
  alignas(64) float in[11][kLanes];
  alignas(64) float shv[48][kLanes];
  for (int l = 0; l < kLanes; ++l) {
    const std::size_t i = std::min(i0 + l, n - 1);
    for (int k = 0; k < 3; ++k) {
      in[k][l] = g.means[i][k];
      in[3 + k][l] = g.log_scales[i][k];
    }
    for (int k = 0; k < 4; ++k)
      in[6 + k][l] = g.rotations[i][k];
    in[10][l] = g.opacity_logits[i];
    const float* sh = g.sh_of(i);
    for (int k = 0; k < 3 * K; ++k)
      shv[k][l] = sh[k];
  }
  const F mx = load<F>(in[0]), my = load<F>(in[1]), mz = load<F>(in[2]);
  const auto& W = V.R;
  const F px = W(0, 0) * mx + W(0, 1) * my + W(0, 2) * mz + V.t.x();
  const F py = W(1, 0) * mx + W(1, 1) * my + W(1, 2) * mz + V.t.y();
  const F pz = W(2, 0) * mx + W(2, 1) * my + W(2, 2) * mz + V.t.z();
  F qw = load<F>(in[6]), qx = load<F>(in[7]), qy = load<F>(in[8]), qz = load<F>(in[9]);
  const F qq = qw * qw + qx * qx + qy * qy + qz * qz;
  I ok = (pz >= V.near_m) & (pz <= V.far_m) & (qq > 0.f);
  const F qinv = 1.f / sqrt_v(qq);
  qw *= qinv;
  qx *= qinv;
  qy *= qinv;
  qz *= qinv;
  // Rq diag(s), then Σ = M Mᵀ and the camera-frame Sc = W Σ Wᵀ (symmetric: 6 values).
  const F s0 = exp_v(load<F>(in[3])), s1 = exp_v(load<F>(in[4])), s2 = exp_v(load<F>(in[5]));
  const F M[3][3] = {{(1.f - 2.f * (qy * qy + qz * qz)) * s0, 2.f * (qx * qy - qw * qz) * s1,
                      2.f * (qx * qz + qw * qy) * s2},
                     {2.f * (qx * qy + qw * qz) * s0, (1.f - 2.f * (qx * qx + qz * qz)) * s1,
                      2.f * (qy * qz - qw * qx) * s2},
                     {2.f * (qx * qz - qw * qy) * s0, 2.f * (qy * qz + qw * qx) * s1,
                      (1.f - 2.f * (qx * qx + qy * qy)) * s2}};
  F S[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c)
      S[c][r] = S[r][c] = M[r][0] * M[c][0] + M[r][1] * M[c][1] + M[r][2] * M[c][2];
  F WS[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      WS[r][c] = W(r, 0) * S[0][c] + W(r, 1) * S[1][c] + W(r, 2) * S[2][c];
  F Sc[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c)
      Sc[c][r] = Sc[r][c] = WS[r][0] * W(c, 0) + WS[r][1] * W(c, 1) + WS[r][2] * W(c, 2);
  // EWA: J = d(u, v)/d(p) with x/z, y/z clamped to 1.3 tan(fov/2), as in 3DGS.
  const F iz = 1.f / pz;
  const F txz = max_v(min_v(px * iz, splat<F>(V.lim_x)), splat<F>(-V.lim_x));
  const F tyz = max_v(min_v(py * iz, splat<F>(V.lim_y)), splat<F>(-V.lim_y));
  const F j00 = V.fx * iz, j02 = -V.fx * txz * iz, j11 = V.fy * iz, j12 = -V.fy * tyz * iz;
  const F a = j00 * (j00 * Sc[0][0] + j02 * Sc[0][2]) + j02 * (j00 * Sc[0][2] + j02 * Sc[2][2]) +
              0.3f;  // the 3DGS low-pass filter
  const F b = j00 * (j11 * Sc[0][1] + j12 * Sc[0][2]) + j02 * (j11 * Sc[1][2] + j12 * Sc[2][2]);
  const F c =
      j11 * (j11 * Sc[1][1] + j12 * Sc[1][2]) + j12 * (j11 * Sc[1][2] + j12 * Sc[2][2]) + 0.3f;
  const F det = a * c - b * b;
  ok &= det > 0.f;
  const F mid = 0.5f * (a + c);
  const F lambda = mid + sqrt_v(max_v(splat<F>(0.1f), mid * mid - det));
  const F r_px = ceil_v(3.f * sqrt_v(lambda));
  ok &= r_px > 0.f;  // false for NaN from non-finite parameters
  if (!any(ok)) return;
  const F u = V.fx * px * iz + V.cx, v = V.fy * py * iz + V.cy;
  const F idet = 1.f / det;
  const F ca = c * idet, cb = -b * idet, cc = a * idet;
  const F o = 1.f / (1.f + exp_v(-load<F>(in[10])));
  // alpha_extent(), lane-wise.
  const F tau = log_v(255.f * o);
  const I reach = tau > 0.f;
  const F min_power = -tau * 1.0001f - 1e-4f;
  const F cdet = ca * cc - cb * cb;
  const I pd = (cdet > 0.f) & (ca > 0.f);
  const F ex = sel(pd, sqrt_v(2.f * tau * cc / cdet) * 1.001f + 0.01f, splat<F>(1e30f));
  const F ey = sel(pd, sqrt_v(2.f * tau * ca / cdet) * 1.001f + 0.01f, splat<F>(1e30f));
  // Colour = max(SH(view dir) + 0.5, 0).
  const F dx = mx - V.centre.x(), dy = my - V.centre.y(), dz = mz - V.centre.z();
  const F dinv = 1.f / sqrt_v(dx * dx + dy * dy + dz * dz);
  const F x = dx * dinv, y = dy * dinv, z = dz * dinv;
  F Y[16];
  {
    using namespace sh_const;
    Y[0] = splat<F>(float(C0));
    if (K > 1) {
      Y[1] = float(-C1) * y;
      Y[2] = float(C1) * z;
      Y[3] = float(-C1) * x;
    }
    if (K > 4) {
      const F xx = x * x, yy = y * y, zz = z * z;
      Y[4] = float(C2[0]) * (x * y);
      Y[5] = float(C2[1]) * (y * z);
      Y[6] = float(C2[2]) * (2.f * zz - xx - yy);
      Y[7] = float(C2[3]) * (x * z);
      Y[8] = float(C2[4]) * (xx - yy);
      if (K > 9) {
        Y[9] = float(C3[0]) * (y * (3.f * xx - yy));
        Y[10] = float(C3[1]) * (x * y * z);
        Y[11] = float(C3[2]) * (y * (4.f * zz - xx - yy));
        Y[12] = float(C3[3]) * (z * (2.f * zz - 3.f * xx - 3.f * yy));
        Y[13] = float(C3[4]) * (x * (4.f * zz - xx - yy));
        Y[14] = float(C3[5]) * (z * (xx - yy));
        Y[15] = float(C3[6]) * (x * (xx - 3.f * yy));
      }
    }
  }
  F col[3];
  for (int ch = 0; ch < 3; ++ch) {
    F sum = splat<F>(0.5f);
    for (int k = 0; k < K; ++k)
      sum += load<F>(shv[3 * k + ch]) * Y[k];
    col[ch] = sum;
  }
  for (int l = 0; l < kLanes && i0 + l < n; ++l) {
    if (!ok[l]) continue;
    // Capped so the int cannot overflow; any cap beyond the image covers the same tiles.
    const int radius = r_px[l] < float(1 << 20) ? static_cast<int>(r_px[l]) : (1 << 20);
    if (tile_rect(u[l], v[l], radius, tiles_x, tiles_y).empty()) continue;
    const std::size_t i = i0 + l;
    out.radii[i] = radius;
    out.means2d[i] = {u[l], v[l]};
    out.conics[i] = {ca[l], cb[l], cc[l]};
    out.depths[i] = pz[l];
    out.opacities[i] = o[l];
    out.extents[i] = reach[l] ? std::array<float, 3>{ex[l], ey[l], min_power[l]}
                              : std::array<float, 3>{-1.f, -1.f, 0.f};
    std::uint8_t clamped = 0;
    for (int ch = 0; ch < 3; ++ch) {
      const float v_ch = col[ch][l];
      if (v_ch < 0.f) clamped |= std::uint8_t(1u << ch);
      out.colors[i][ch] = v_ch < 0.f ? 0.f : v_ch;
    }
    out.color_clamped[i] = clamped;
  }
}
