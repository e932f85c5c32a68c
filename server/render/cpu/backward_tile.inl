// Internal to backward.cpp: the float tile kernel of the backward pass, for the instruction
// set of the namespace that includes it (simd.hpp says how; the including namespace
// declares F, I and kLanes and includes simd_ops.inl first). No include guard: included once per
// instruction set.

// The screen-space gradients of every entry of tile `tile`'s list, into c.slot_grads
// (kNumGrads per slot), splat-major from back to front.
void bwd_tile(const BwdTileF& c, int tile, BwdScratchF& sc) {
  using R = Rules<float>;
  const TileBins& bins = *c.bins;
  const ForwardState<float>& st = *c.st;
  const ImageGradsT<float>& dL = *c.dL;
  const int m = detail::gather_tile(*c.splats, bins, tile, sc.splats);
  if (m == 0) return;
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  std::fill(sc.taken, sc.taken + kPix, 0);
  std::fill(sc.tr, sc.tr + kPix, 0.f);
  std::fill(sc.rec_g, sc.rec_g + kPix, 0.f);
  std::fill(sc.gr, sc.gr + kPix, 0.f);
  std::fill(sc.gg, sc.gg + kPix, 0.f);
  std::fill(sc.gb, sc.gb + kPix, 0.f);
  std::fill(sc.gd, sc.gd + kPix, 0.f);
  std::fill(sc.tgT, sc.tgT + kPix, 0.f);
  std::int32_t max_taken = 0;
  std::int32_t row_taken[kTileSize] = {};
  for (int py = pr.y0; py < pr.y1; ++py)
    for (int px = pr.x0; px < pr.x1; ++px) {
      const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
      const std::size_t p = std::size_t(py) * c.W + px;
      const std::int32_t t = static_cast<std::int32_t>(st.n_taken[p]);
      sc.taken[q] = t;
      max_taken = std::max(max_taken, t);
      row_taken[py - pr.y0] = std::max(row_taken[py - pr.y0], t);
      sc.tr[q] = st.final_T[p];
      sc.gr[q] = c.has_rgb ? dL.rgb[3 * p] : 0.f;
      sc.gg[q] = c.has_rgb ? dL.rgb[3 * p + 1] : 0.f;
      sc.gb[q] = c.has_rgb ? dL.rgb[3 * p + 2] : 0.f;
      sc.gd[q] = c.has_depth ? dL.depth[p] : 0.f;
      sc.tgT[q] = sc.tr[q] * (sc.gr[q] * c.bg[0] + sc.gg[q] * c.bg[1] + sc.gb[q] * c.bg[2] -
                              (c.has_alpha ? dL.alpha[p] : 0.f));
    }
  const std::uint32_t base = bins.tile_offsets[tile];
  const std::uint8_t* const hit = st.entry_hit.data() + base;
  for (int j = m - 1; j >= 0; --j) {
    float* dst = c.slot_grads + std::size_t(bins.slots[base + j]) * kNumGrads;
    if (j >= 4) {  // the slots are scattered: start the next ones' cache misses early
      const float* ahead = c.slot_grads + std::size_t(bins.slots[base + j - 4]) * kNumGrads;
      __builtin_prefetch(ahead, 1);
      __builtin_prefetch(ahead + kNumGrads - 1, 1);
    }
    const Splat<float>& s = sc.splats[j];
    const detail::PixelRange box =
        // Only splats some pixel took (in the forward) have gradients: the others fail
        // alpha >= 1/255 or lie behind every pixel's last one wherever they reach.
        j < max_taken && hit[j] ? clip_box_k(pr, s) : detail::PixelRange{0, 0, 0, 0};
    if (box.x1 <= box.x0 || box.y1 <= box.y0) {
      std::fill(dst, dst + kNumGrads, 0.f);
      continue;
    }
    // The sums, in the slots of the gradients they become (kSx = kMx, ...).
    enum : int { kSx = kMx, kSy = kMy, kSxx = kCa, kSxy = kCb, kSyy = kCc };
    F acc[kNumGrads];
    for (int k = 0; k < kNumGrads; ++k)
      acc[k] = F{};
    const int bx0 = box.x0 - pr.x0, bx1 = box.x1 - pr.x0;
    const int c0 = bx0 / kLanes, c1 = (bx1 - 1) / kLanes;
    const I jv = splat<I>(j);
    const F mx = splat<F>(s.mx), ca = splat<F>(s.ca), cb = splat<F>(s.cb);
    const F op = splat<F>(s.opacity), sr = splat<F>(s.r), sg = splat<F>(s.g), sb = splat<F>(s.b),
            sz = splat<F>(s.z);
    // The splat's row blocks that some pixel behind it reaches, then their arithmetic two
    // blocks at a time, statement by statement: each block's chain (falloff, exp, alpha,
    // division) is long, and interleaving two lets the core overlap them.
    constexpr int kMaxBlocks = kTileSize * (kTileSize / kLanes);
    I inbox_b[kMaxBlocks];
    F dx_b[kMaxBlocks];
    float dy_b[kMaxBlocks];
    int o_b[kMaxBlocks];
    int nb = 0;
    for (int py = box.y0; py < box.y1; ++py) {
      if (j >= row_taken[py - pr.y0]) continue;  // behind every pixel's last Gaussian
      const int row = (py - pr.y0) * kTileSize;
      for (int ch = c0; ch <= c1; ++ch) {
        const int o = row + kLanes * ch;
        const I col = iotai() + kLanes * ch;
        const I inbox = (col >= bx0) & (col < bx1) & (load<I>(sc.taken + o) > jv);
        if (!any(inbox)) continue;
        inbox_b[nb] = inbox;
        dx_b[nb] = mx - (splat<F>(float(pr.x0 + kLanes * ch)) + iota());
        dy_b[nb] = s.my - float(py);
        o_b[nb] = o;
        ++nb;
      }
    }
    const auto blocks = [&](auto n_const, int b) RMGS_SIMD_LAMBDA {
      constexpr int U = decltype(n_const)::value;
      F dx[U], dy[U], power[U], G[U], oG[U], alpha[U];
      I ok[U];
      for (int u = 0; u < U; ++u) {
        dx[u] = dx_b[b + u];
        dy[u] = splat<F>(dy_b[b + u]);
        power[u] = power_row(ca, cb, dx[u], dy[u], s.cc * dy_b[b + u] * dy_b[b + u]);
      }
      for (int u = 0; u < U; ++u)
        G[u] = exp_nonpositive(power[u]);
      for (int u = 0; u < U; ++u) {
        oG[u] = op * G[u];
        alpha[u] = sel(oG[u] < R::kMaxAlpha, oG[u], splat<F>(R::kMaxAlpha));
        // (power <= 0 folded into alpha: GCC 12 lowers a three-way mask AND lane by lane.)
        ok[u] = inbox_b[b + u] & (sel(power[u] <= 0.f, alpha[u], F{}) >= R::kMinAlpha);
      }
      for (int u = 0; u < U; ++u) {
        const int o = o_b[b + u];
        const F tr = load<F>(sc.tr + o), rec_g = load<F>(sc.rec_g + o);
        const F gr = load<F>(sc.gr + o), gg = load<F>(sc.gg + o), gb = load<F>(sc.gb + o),
                gd = load<F>(sc.gd + o), tgT = load<F>(sc.tgT + o);
        const F one_minus = 1.f - alpha[u];
        const F inv_one_minus = 1.f / one_minus;  // one division for both uses
        const F tr_i = tr * inv_one_minus;        // transmittance in front of splat j
        const F w = and_zero(ok[u], alpha[u] * tr_i);
        acc[kR] += w * gr;
        acc[kG] += w * gg;
        acc[kB] += w * gb;
        acc[kZ] += w * gd;
        // The splat's colour and depth against this pixel's gradient; the composite behind
        // it enters only through rec_g (see BwdScratchF).
        const F own_g = sr * gr + sg * gg + sb * gb + sz * gd;
        const F dalpha = tr_i * (own_g - rec_g) - tgT * inv_one_minus;
        store(sc.rec_g + o, sel(ok[u], alpha[u] * own_g + one_minus * rec_g, rec_g));
        store(sc.tr + o, sel(ok[u], tr_i, tr));
        // Where alpha is clamped it is flat in o and G.
        const F da = and_zero(ok[u] & (oG[u] < R::kMaxAlpha), dalpha);
        acc[kOpacity] += G[u] * da;
        // dL/dpower times the five monomials of the mean and conic gradients; the splat's
        // constants (ca, cb, cc, -1/2) are applied once to the sums, after the loop.
        const F dpow = oG[u] * da;
        const F h = dpow * dx[u];
        acc[kSx] += h;
        acc[kSy] += dpow * dy[u];
        acc[kSxx] += h * dx[u];
        acc[kSxy] += h * dy[u];
        acc[kSyy] += dpow * dy[u] * dy[u];
      }
    };
    int b = 0;
    for (; b + 2 <= nb; b += 2)
      blocks(std::integral_constant<int, 2>{}, b);
    if (b < nb) blocks(std::integral_constant<int, 1>{}, b);
    static_assert(kNumGrads == 10, "hsum10 reduces ten sums");
    float sum[kNumGrads];
    hsum10(acc, sum);
    // power = -(ca dx² + cc dy²)/2 - cb dx dy with dx = mx - px, dy = my - py.
    dst[kMx] = -(s.ca * sum[kSx] + s.cb * sum[kSy]);
    dst[kMy] = -(s.cc * sum[kSy] + s.cb * sum[kSx]);
    dst[kCa] = -0.5f * sum[kSxx];
    dst[kCb] = -sum[kSxy];
    dst[kCc] = -0.5f * sum[kSyy];
    for (int k : {kOpacity, kR, kG, kB, kZ})
      dst[k] = sum[k];
  }
}
