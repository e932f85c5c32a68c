// Internal to projection.cpp: the float backward of the projection for kLanes Gaussians at a
// time, for the instruction set of the namespace that includes it (simd.hpp says how; the
// including namespace declares F, I and kLanes and includes simd_ops.inl first). The same
// chain rule as project_backward<float>'s scalar loop, lane-wise. No include guard.

// Chains sg back to the parameters of Gaussians [i0, min(i0 + kLanes, n)) into out.params
// (every element of them written; culled Gaussians get zeros).
void project_backward_lanes(const map::Gaussians& g, const ViewT<float>& V,
                            const ProjectedT<float>& proj, const ScreenGradsT<float>& sg,
                            std::size_t i0, GaussianGrads& out) {
  const std::size_t n = g.size();
  const int K = g.sh_coeffs();
  enum : int {
    kM,
    kLs = 3,
    kQ = 6,
    kCn = 10,
    kGu = 13,
    kGc = 15,
    kGz = 18,
    kGcol = 19,
    kGo = 22,
    kFields = 23
  };
  alignas(64) float in[kFields][kLanes];
  alignas(64) float shv[48][kLanes];
  alignas(64) std::int32_t live[kLanes], clamped[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    const std::size_t i = std::min(i0 + l, n - 1);
    live[l] = i0 + l < n && proj.radii[i] > 0 ? -1 : 0;
    clamped[l] = proj.color_clamped[i];
    for (int k = 0; k < 3; ++k) {
      in[kM + k][l] = g.means[i][k];
      in[kLs + k][l] = g.log_scales[i][k];
      in[kCn + k][l] = proj.conics[i][k];
      in[kGc + k][l] = sg.conics[i][k];
      in[kGcol + k][l] = sg.colors[i][k];
    }
    for (int k = 0; k < 4; ++k)
      in[kQ + k][l] = g.rotations[i][k];
    in[kGu][l] = sg.means2d[i].x();
    in[kGu + 1][l] = sg.means2d[i].y();
    in[kGz][l] = sg.depths[i];
    in[kGo][l] = sg.opacities[i];
    const float* sh = g.sh_of(i);
    for (int k = 0; k < 3 * K; ++k)
      shv[k][l] = sh[k];
  }
  const auto& W = V.R;
  const F mx = load<F>(in[kM]), my = load<F>(in[kM + 1]), mz = load<F>(in[kM + 2]);
  const F x = W(0, 0) * mx + W(0, 1) * my + W(0, 2) * mz + V.t.x();
  const F y = W(1, 0) * mx + W(1, 1) * my + W(1, 2) * mz + V.t.y();
  const F z = W(2, 0) * mx + W(2, 1) * my + W(2, 2) * mz + V.t.z();
  // The forward's EWA quantities again (see projection_lanes.inl).
  F q[4] = {load<F>(in[kQ]), load<F>(in[kQ + 1]), load<F>(in[kQ + 2]), load<F>(in[kQ + 3])};
  const F qnorm = sqrt_v(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const F qinv = 1.f / qnorm;
  for (F& c : q)
    c *= qinv;
  const F qw = q[0], qx = q[1], qy = q[2], qz = q[3];
  const F s[3] = {exp_v(load<F>(in[kLs])), exp_v(load<F>(in[kLs + 1])),
                  exp_v(load<F>(in[kLs + 2]))};
  const F Rq[3][3] = {
      {1.f - 2.f * (qy * qy + qz * qz), 2.f * (qx * qy - qw * qz), 2.f * (qx * qz + qw * qy)},
      {2.f * (qx * qy + qw * qz), 1.f - 2.f * (qx * qx + qz * qz), 2.f * (qy * qz - qw * qx)},
      {2.f * (qx * qz - qw * qy), 2.f * (qy * qz + qw * qx), 1.f - 2.f * (qx * qx + qy * qy)}};
  F M[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      M[r][c] = Rq[r][c] * s[c];
  F S[3][3], WS[3][3], Sc[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c)
      S[c][r] = S[r][c] = M[r][0] * M[c][0] + M[r][1] * M[c][1] + M[r][2] * M[c][2];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      WS[r][c] = W(r, 0) * S[0][c] + W(r, 1) * S[1][c] + W(r, 2) * S[2][c];
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c)
      Sc[c][r] = Sc[r][c] = WS[r][0] * W(c, 0) + WS[r][1] * W(c, 1) + WS[r][2] * W(c, 2);
  const F iz = 1.f / z, iz2 = iz * iz;
  const F xz = x * iz, yz = y * iz;
  const I clamp_x = (xz < -V.lim_x) | (xz > V.lim_x);
  const I clamp_y = (yz < -V.lim_y) | (yz > V.lim_y);
  const F txz = max_v(min_v(xz, splat<F>(V.lim_x)), splat<F>(-V.lim_x));
  const F tyz = max_v(min_v(yz, splat<F>(V.lim_y)), splat<F>(-V.lim_y));
  const F J[2][3] = {{V.fx * iz, F{}, -V.fx * txz * iz}, {F{}, V.fy * iz, -V.fy * tyz * iz}};

  // Screen mean u = fx x/z + cx, v = fy y/z + cy; depth z.
  const F gu = load<F>(in[kGu]), gv = load<F>(in[kGu + 1]);
  F dp[3] = {gu * V.fx * iz, gv * V.fy * iz,
             -(gu * V.fx * x + gv * V.fy * y) * iz2 + load<F>(in[kGz])};
  // Conic = inverse(Σ2D): dL/dΣ2D = -C G C with G the (symmetric) conic gradient.
  const F c0 = load<F>(in[kCn]), c1 = load<F>(in[kCn + 1]), c2 = load<F>(in[kCn + 2]);
  const F g0 = load<F>(in[kGc]), g1 = 0.5f * load<F>(in[kGc + 1]), g2 = load<F>(in[kGc + 2]);
  const F cg00 = c0 * g0 + c1 * g1, cg01 = c0 * g1 + c1 * g2;
  const F cg10 = c1 * g0 + c2 * g1, cg11 = c1 * g1 + c2 * g2;
  const F G2[2][2] = {{-(cg00 * c0 + cg01 * c1), -(cg00 * c1 + cg01 * c2)},
                      {-(cg10 * c0 + cg11 * c1), -(cg10 * c1 + cg11 * c2)}};
  // Σ2D = J Sc Jᵀ (+0.3 I): dSc = Jᵀ G2 J, dJ = 2 G2 J Sc.
  F A[2][3];
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k)
      A[r][k] = G2[r][0] * J[0][k] + G2[r][1] * J[1][k];
  F dSc[3][3];
  for (int k = 0; k < 3; ++k)
    for (int m = 0; m < 3; ++m)
      dSc[k][m] = J[0][k] * A[0][m] + J[1][k] * A[1][m];
  F dJ[2][3];
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k)
      dJ[r][k] = 2.f * (A[r][0] * Sc[0][k] + A[r][1] * Sc[1][k] + A[r][2] * Sc[2][k]);
  // J00 = fx/z, J11 = fy/z, J02 = -fx tx/z with tx = clamp(x/z) (constant when clamped).
  dp[0] += and_zero(~clamp_x, -V.fx * iz2 * dJ[0][2]);
  dp[1] += and_zero(~clamp_y, -V.fy * iz2 * dJ[1][2]);
  dp[2] += -V.fx * iz2 * dJ[0][0] - V.fy * iz2 * dJ[1][1] +
           sel(clamp_x, splat<F>(1.f), splat<F>(2.f)) * V.fx * txz * iz2 * dJ[0][2] +
           sel(clamp_y, splat<F>(1.f), splat<F>(2.f)) * V.fy * tyz * iz2 * dJ[1][2];

  // Sc = W Σ Wᵀ, Σ = M Mᵀ, M = Rq diag(s).
  F T1[3][3], dSigma[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      T1[r][c] = dSc[r][0] * W(0, c) + dSc[r][1] * W(1, c) + dSc[r][2] * W(2, c);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      dSigma[r][c] = W(0, r) * T1[0][c] + W(1, r) * T1[1][c] + W(2, r) * T1[2][c];
  F dM[3][3], Gr[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      dM[r][c] = 2.f * (dSigma[r][0] * M[0][c] + dSigma[r][1] * M[1][c] + dSigma[r][2] * M[2][c]);
      Gr[r][c] = dM[r][c] * s[c];
    }
  F dls[3];
  for (int j = 0; j < 3; ++j)
    dls[j] = (Rq[0][j] * dM[0][j] + Rq[1][j] * dM[1][j] + Rq[2][j] * dM[2][j]) * s[j];
  F dq[4];
  dq[0] = 2.f * (-qz * Gr[0][1] + qy * Gr[0][2] + qz * Gr[1][0] - qx * Gr[1][2] - qy * Gr[2][0] +
                 qx * Gr[2][1]);
  dq[1] = 2.f * (qy * Gr[0][1] + qz * Gr[0][2] + qy * Gr[1][0] - 2.f * qx * Gr[1][1] -
                 qw * Gr[1][2] + qz * Gr[2][0] + qw * Gr[2][1] - 2.f * qx * Gr[2][2]);
  dq[2] = 2.f * (-2.f * qy * Gr[0][0] + qx * Gr[0][1] + qw * Gr[0][2] + qx * Gr[1][0] +
                 qz * Gr[1][2] - qw * Gr[2][0] + qz * Gr[2][1] - 2.f * qy * Gr[2][2]);
  dq[3] = 2.f * (-2.f * qz * Gr[0][0] - qw * Gr[0][1] + qx * Gr[0][2] + qw * Gr[1][0] -
                 2.f * qz * Gr[1][1] + qy * Gr[1][2] + qx * Gr[2][0] + qy * Gr[2][1]);
  // Through q / |q|.
  const F qdq = q[0] * dq[0] + q[1] * dq[1] + q[2] * dq[2] + q[3] * dq[3];
  F drot[4];
  for (int k = 0; k < 4; ++k)
    drot[k] = (dq[k] - q[k] * qdq) * qinv;
  F dmean[3];
  for (int c = 0; c < 3; ++c)
    dmean[c] = W(0, c) * dp[0] + W(1, c) * dp[1] + W(2, c) * dp[2];

  // Colour = max(SH(dir) + 0.5, 0), dir = (mean - centre) / |mean - centre|.
  const F ex = mx - V.centre.x(), ey = my - V.centre.y(), ez = mz - V.centre.z();
  const F dnorm = sqrt_v(ex * ex + ey * ey + ez * ez);
  const F dinv = 1.f / dnorm;
  const F dx = ex * dinv, dy = ey * dinv, dz = ez * dinv;
  // Basis values and their gradients (sh_basis, lane-wise).
  F Y[16], dY[16][3];
  const auto set = [&Y, &dY](int k, double c, F v, F gx, F gy, F gz) RMGS_SIMD_LAMBDA {
    Y[k] = float(c) * v;
    dY[k][0] = float(c) * gx;
    dY[k][1] = float(c) * gy;
    dY[k][2] = float(c) * gz;
  };
  const F zero{}, one = splat<F>(1.f);
  {
    using namespace sh_const;
    set(0, C0, one, zero, zero, zero);
    if (K > 1) {
      set(1, -C1, dy, zero, one, zero);
      set(2, C1, dz, zero, zero, one);
      set(3, -C1, dx, one, zero, zero);
    }
    if (K > 4) {
      const F xx = dx * dx, yy = dy * dy, zz = dz * dz;
      set(4, C2[0], dx * dy, dy, dx, zero);
      set(5, C2[1], dy * dz, zero, dz, dy);
      set(6, C2[2], 2.f * zz - xx - yy, -2.f * dx, -2.f * dy, 4.f * dz);
      set(7, C2[3], dx * dz, dz, zero, dx);
      set(8, C2[4], xx - yy, 2.f * dx, -2.f * dy, zero);
      if (K > 9) {
        set(9, C3[0], dy * (3.f * xx - yy), 6.f * dx * dy, 3.f * (xx - yy), zero);
        set(10, C3[1], dx * dy * dz, dy * dz, dx * dz, dx * dy);
        set(11, C3[2], dy * (4.f * zz - xx - yy), -2.f * dx * dy, 4.f * zz - xx - 3.f * yy,
            8.f * dy * dz);
        set(12, C3[3], dz * (2.f * zz - 3.f * xx - 3.f * yy), -6.f * dx * dz, -6.f * dy * dz,
            6.f * zz - 3.f * xx - 3.f * yy);
        set(13, C3[4], dx * (4.f * zz - xx - yy), 4.f * zz - 3.f * xx - yy, -2.f * dx * dy,
            8.f * dx * dz);
        set(14, C3[5], dz * (xx - yy), 2.f * dx * dz, -2.f * dy * dz, xx - yy);
        set(15, C3[6], dx * (xx - 3.f * yy), 3.f * (xx - yy), -6.f * dx * dy, zero);
      }
    }
  }
  const I cl = load<I>(clamped);
  F gcol[3];
  for (int ch = 0; ch < 3; ++ch)
    gcol[ch] = and_zero((cl & (1 << ch)) == 0, load<F>(in[kGcol + ch]));
  F ddir[3] = {zero, zero, zero};
  for (int k = 0; k < K; ++k) {
    const F sk = gcol[0] * load<F>(shv[3 * k]) + gcol[1] * load<F>(shv[3 * k + 1]) +
                 gcol[2] * load<F>(shv[3 * k + 2]);
    for (int c = 0; c < 3; ++c)
      ddir[c] += sk * dY[k][c];
  }
  const F dd = dx * ddir[0] + dy * ddir[1] + dz * ddir[2];
  dmean[0] += (ddir[0] - dx * dd) * dinv;
  dmean[1] += (ddir[1] - dy * dd) * dinv;
  dmean[2] += (ddir[2] - dz * dd) * dinv;

  alignas(64) float o[kLanes];
  for (int l = 0; l < kLanes; ++l)
    o[l] = proj.opacities[std::min(i0 + l, n - 1)];
  const F op = load<F>(o);
  const F dlogit = load<F>(in[kGo]) * op * (1.f - op);

  // Lanes back to Gaussians, through row-per-field buffers.
  alignas(64) float res[11][kLanes];
  alignas(64) float dshv[48][kLanes];
  for (int c = 0; c < 3; ++c) {
    store(res[c], dmean[c]);
    store(res[3 + c], dls[c]);
  }
  for (int k = 0; k < 4; ++k)
    store(res[6 + k], drot[k]);
  store(res[10], dlogit);
  for (int k = 0; k < K; ++k)
    for (int ch = 0; ch < 3; ++ch)
      store(dshv[3 * k + ch], gcol[ch] * Y[k]);
  for (int l = 0; l < kLanes && i0 + l < n; ++l) {
    const std::size_t i = i0 + l;
    // Culled: zeros (their lanes may hold NaN).
    const auto val = [&](const float* row) { return live[l] ? row[l] : 0.f; };
    out.params.means[i] = {val(res[0]), val(res[1]), val(res[2])};
    out.params.log_scales[i] = {val(res[3]), val(res[4]), val(res[5])};
    out.params.rotations[i] = {val(res[6]), val(res[7]), val(res[8]), val(res[9])};
    out.params.opacity_logits[i] = val(res[10]);
    float* dsh = out.params.sh_of(i);
    for (int k = 0; k < 3 * K; ++k)
      dsh[k] = val(dshv[k]);
  }
}
