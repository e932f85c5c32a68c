// Internal to forward.cpp: the float tile kernel of the forward pass, for the instruction
// set of the namespace that includes it (simd.hpp says how; the including namespace
// declares F, I and kLanes and includes simd_ops.inl first). No include guard: included once per
// instruction set.

// Composites tile `tile` pixel-major (see FwdScratchF) into c.img and c.st, and marks the
// list entries some pixel took in c.used.
void fwd_tile(const FwdTileF& c, int tile, FwdScratchF& sc) {
  using R = Rules<float>;
  constexpr int kPerRow = kTileSize / kLanes;
  constexpr int kBlocks = kTileSize * kPerRow;
  const TileBins& bins = *c.bins;
  const int m = detail::gather_tile(*c.splats, bins, tile, sc.splats);
  const std::uint32_t base = bins.tile_offsets[tile];
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  const int tile_w = pr.x1 - pr.x0;

  // Bin the tile's splats to the blocks their clip boxes reach, keeping list order.
  // Grown only (a resize down and up again would zero-fill the difference each tile).
  if (sc.lists.size() < std::size_t(kBlocks) * m) sc.lists.resize(std::size_t(kBlocks) * m * 2);
  if (sc.box_x.size() < 2 * std::size_t(m)) sc.box_x.resize(4 * std::size_t(m));
  if (sc.hit.size() < std::size_t(m)) sc.hit.resize(2 * std::size_t(m));
  std::fill_n(sc.hit.begin(), m, std::uint8_t{0});
  int count[kBlocks] = {};
  for (int j = 0; j < m; ++j) {
    const detail::PixelRange box = detail::clip_box(pr, sc.splats[j]);
    if (box.x1 <= box.x0 || box.y1 <= box.y0) continue;
    const int bx0 = box.x0 - pr.x0, bx1 = box.x1 - pr.x0;
    sc.box_x[2 * j] = bx0;
    sc.box_x[2 * j + 1] = bx1;
    const int c0 = bx0 / kLanes, c1 = (bx1 - 1) / kLanes;
    for (int r = box.y0 - pr.y0; r < box.y1 - pr.y0; ++r)
      for (int ch = c0; ch <= c1; ++ch) {
        const int b = r * kPerRow + ch;
        sc.lists[std::size_t(b) * m + count[b]++] = static_cast<std::uint32_t>(j);
      }
  }

  RenderImagesT<float>& img = *c.img;
  ForwardState<float>& st = *c.st;
  for (int b = 0; b < kBlocks; ++b) {
    const int row = b / kPerRow, first = (b % kPerRow) * kLanes;
    const int py = pr.y0 + row;
    if (py >= pr.y1 || first >= tile_w) continue;
    const float pyf = float(py);
    const I col = iotai() + first;
    const F px = splat<F>(float(pr.x0 + first)) + iota();
    const unsigned all = (1u << kLanes) - 1;
    I done = col >= tile_w;  // lanes beyond the image never composite
    F tr = splat<F>(1.f), cr{}, cg{}, cb{}, cd{};
    I taken{}, contributors{};
    const std::uint32_t* list = sc.lists.data() + std::size_t(b) * m;
    for (int k = 0; k < count[b]; ++k) {
      if (bits(done) == all) break;  // the block is saturated
      const int j = static_cast<int>(list[k]);
      const Splat<float>& s = sc.splats[j];
      const I live = (col >= sc.box_x[2 * j]) & (col < sc.box_x[2 * j + 1]) & ~done;
      const float dys = s.my - pyf;
      const F dx = splat<F>(s.mx) - px;
      const F power =
          power_row(splat<F>(s.ca), splat<F>(s.cb), dx, splat<F>(dys), s.cc * dys * dys);
      // (No min_power test: it only spares the scalar loop an exp(), and below it alpha
      // < 1/255 anyway.)
      const F oG = s.opacity * exp_nonpositive(power);
      const F alpha = sel(oG < R::kMaxAlpha, oG, splat<F>(R::kMaxAlpha));
      // No branch on cand: a skip would mispredict often and stall on the exp chain;
      // without it, successive splats' arithmetic overlaps.
      const I cand = live & ~(power > 0.f) & ~(alpha < R::kMinAlpha);
      const F next = tr * (1.f - alpha);
      const I low = next < R::kMinTransmittance;
      const I take = cand & ~low;
      done |= cand & low;
      const F w = and_zero(take, alpha * tr);  // adding 0 elsewhere: no selects
      cr += s.r * w;
      cg += s.g * w;
      cb += s.b * w;
      cd += s.z * w;
      tr = sel(take, next, tr);
      taken = sel(take, splat<I>(j + 1), taken);
      contributors -= take;  // lanes are -1 where set
      sc.hit[j] |= static_cast<std::uint8_t>(any(take));
    }
    for (int l = 0; l < kLanes && first + l < tile_w; ++l) {
      const std::size_t p = std::size_t(py) * c.W + (pr.x0 + first + l);
      img.rgb[3 * p] = cr[l] + tr[l] * c.bg[0];
      img.rgb[3 * p + 1] = cg[l] + tr[l] * c.bg[1];
      img.rgb[3 * p + 2] = cb[l] + tr[l] * c.bg[2];
      img.depth[p] = cd[l];
      img.alpha[p] = 1.f - tr[l];
      img.contributors[p] = static_cast<std::uint32_t>(contributors[l]);
      st.final_T[p] = tr[l];
      st.n_taken[p] = static_cast<std::uint32_t>(taken[l]);
    }
  }
  for (int j = 0; j < m; ++j)
    if (sc.hit[j]) c.used[bins.slots[base + j]] = 1;
}
