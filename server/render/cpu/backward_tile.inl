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
  std::fill(sc.taken, sc.taken + kPixPadded, 0);
  std::fill(sc.tr, sc.tr + kPixPadded, 0.f);
  std::fill(sc.rec_g, sc.rec_g + kPixPadded, 0.f);
  std::fill(sc.gr, sc.gr + kPixPadded, 0.f);
  std::fill(sc.gg, sc.gg + kPixPadded, 0.f);
  std::fill(sc.gb, sc.gb + kPixPadded, 0.f);
  std::fill(sc.gd, sc.gd + kPixPadded, 0.f);
  std::fill(sc.tgT, sc.tgT + kPixPadded, 0.f);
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
        j < max_taken && hit[j] ? detail::clip_box(pr, s) : detail::PixelRange{0, 0, 0, 0};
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
    // The splat's pixel blocks that some pixel behind it reaches, then their arithmetic two
    // blocks at a time, statement by statement: each block's chain (falloff, exp, alpha,
    // division) is long, and interleaving two lets the core overlap them. A block is two
    // half vectors at o0 and o1: a row's (o1 = o0 + kLanes / 2) or, with 16 lanes and a
    // box at most 8 columns wide, the box's columns in two rows (o1 = o0 + kTileSize),
    // which halves the blocks of the narrow splats that make up most lists.
    constexpr int kMaxBlocks = kTileSize * (kTileSize / kLanes);
    constexpr int kHalf = kLanes / 2;
    I inbox_b[kMaxBlocks];
    F dx_b[kMaxBlocks], dy_b[kMaxBlocks];
    int o0_b[kMaxBlocks], o1_b[kMaxBlocks];
    int nb = 0;
    const auto add_block = [&](int o0, int o1, I taken, I col, I row, I valid) RMGS_SIMD_LAMBDA {
      const I inbox = valid & (taken > jv);
      if (!any(inbox)) return;
      inbox_b[nb] = inbox;
      dx_b[nb] = mx - __builtin_convertvector(col + pr.x0, F);
      dy_b[nb] = splat<F>(s.my) - __builtin_convertvector(row + pr.y0, F);
      o0_b[nb] = o0;
      o1_b[nb] = o1;
      ++nb;
    };
    const I lane = iotai();
    const bool paired = kLanes == 16 && bx1 - bx0 <= kHalf;
    if (paired) {
      const I col = (lane & (kHalf - 1)) + bx0, second = lane >> 3;  // second row's lanes
      const I in_cols = col < bx1;
      for (int r = box.y0 - pr.y0; r < box.y1 - pr.y0; r += 2) {
        const bool pair = r + 1 < box.y1 - pr.y0;
        if (j >= std::max(row_taken[r], pair ? row_taken[r + 1] : 0)) continue;
        const int o0 = r * kTileSize + bx0;
        add_block(o0, o0 + kTileSize, load_halves<I>(sc.taken, o0, o0 + kTileSize), col, second + r,
                  in_cols & (pair ? ~I{} : second == 0));
      }
    } else {
      for (int r = box.y0 - pr.y0; r < box.y1 - pr.y0; ++r) {
        if (j >= row_taken[r]) continue;  // behind every pixel's last Gaussian
        for (int ch = c0; ch <= c1; ++ch) {
          const I col = lane + kLanes * ch;
          const int o0 = r * kTileSize + kLanes * ch;
          add_block(o0, o0 + kHalf, load<I>(sc.taken + o0), col, splat<I>(r),
                    (col >= bx0) & (col < bx1));
        }
      }
    }
    const auto blocks = [&](auto n_const, auto paired_const, int b) RMGS_SIMD_LAMBDA {
      constexpr int U = decltype(n_const)::value;
      constexpr bool P = decltype(paired_const)::value;
      F dx[U], dy[U], power[U], G[U], oG[U], alpha[U];
      I ok[U];
      for (int u = 0; u < U; ++u) {
        dx[u] = dx_b[b + u];
        dy[u] = dy_b[b + u];
        power[u] = power_row(ca, cb, dx[u], dy[u], s.cc * dy[u] * dy[u]);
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
        const int o0 = o0_b[b + u], o1 = o1_b[b + u];
        const F tr = load_block<P, F>(sc.tr, o0, o1), rec_g = load_block<P, F>(sc.rec_g, o0, o1);
        const F gr = load_block<P, F>(sc.gr, o0, o1), gg = load_block<P, F>(sc.gg, o0, o1),
                gb = load_block<P, F>(sc.gb, o0, o1), gd = load_block<P, F>(sc.gd, o0, o1),
                tgT = load_block<P, F>(sc.tgT, o0, o1);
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
        store_block<P>(sc.rec_g, o0, o1, sel(ok[u], alpha[u] * own_g + one_minus * rec_g, rec_g));
        store_block<P>(sc.tr, o0, o1, sel(ok[u], tr_i, tr));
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
    const auto run = [&](auto paired) RMGS_SIMD_LAMBDA {
      int b = 0;
      for (; b + 2 <= nb; b += 2)
        blocks(std::integral_constant<int, 2>{}, paired, b);
      if (b < nb) blocks(std::integral_constant<int, 1>{}, paired, b);
    };
    if (paired)
      run(std::true_type{});
    else
      run(std::false_type{});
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
