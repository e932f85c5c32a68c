// Internal to forward.cpp: the float tile kernel of the forward pass, for the instruction
// set of the namespace that includes it (simd.hpp says how; the including namespace
// declares F, I and kLanes and includes simd_ops.inl first). No include guard: included once per
// instruction set.

// Composites tile `tile` pixel-major (see FwdScratchF) into c.img and c.st, and marks the
// list entries some pixel took in c.used and c.entry_hit.
void fwd_tile(const FwdTileF& c, int tile, FwdScratchF& sc) {
  using R = Rules<float>;
  // A block: kBlockW columns by kBlockH rows, one vector: 8x2 with 16 lanes, which lists a
  // narrow splat in about half as many blocks as whole rows would, and 8x1 with 8.
  constexpr int kBlockW = 8, kBlockH = kLanes / kBlockW;
  constexpr int kPerRow = kTileSize / kBlockW;
  constexpr int kBlocks = kPerRow * (kTileSize / kBlockH);
  const I lane_col = iotai() & (kBlockW - 1), lane_row = iotai() / kBlockW;
  const TileBins& bins = *c.bins;
  const int m = detail::gather_tile(*c.splats, bins, tile, sc.splats);
  const std::uint32_t base = bins.tile_offsets[tile];
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  const int tile_w = pr.x1 - pr.x0, tile_h = pr.y1 - pr.y0;

  // The splats' clip boxes, tile-relative, as four arrays of m_pad (padding: empty boxes).
  // Grown only (a resize down and up again would zero-fill the difference each tile).
  const int m_pad = (m + kLanes - 1) / kLanes * kLanes;
  if (sc.boxes.size() < 4 * std::size_t(m_pad)) sc.boxes.resize(8 * std::size_t(m_pad));
  std::int32_t* const box_x0 = sc.boxes.data();
  std::int32_t* const box_x1 = box_x0 + m_pad;
  std::int32_t* const box_y0 = box_x1 + m_pad;
  std::int32_t* const box_y1 = box_y0 + m_pad;
  for (int j = 0; j < m; ++j) {
    const detail::PixelRange box = detail::clip_box(pr, sc.splats[j]);
    box_x0[j] = box.x0 - pr.x0;
    box_x1[j] = box.x1 - pr.x0;
    box_y0[j] = box.y0 - pr.y0;
    box_y1[j] = box.x1 > box.x0 ? box.y1 - pr.y0 : box_y0[j];  // no columns: no rows
  }
  for (int j = m; j < m_pad; ++j)
    box_x0[j] = box_x1[j] = box_y0[j] = box_y1[j] = 0;
  if (sc.hit.size() < std::size_t(m)) sc.hit.resize(2 * std::size_t(m));
  std::fill_n(sc.hit.begin(), m, std::uint8_t{0});

  // Each block's list: the splats whose box reaches it, in list order, picked kLanes at a
  // time by comparing the boxes and compressing the indices of those that pass.
  if (sc.lists.size() < std::size_t(kBlocks) * m_pad)
    sc.lists.resize(2 * std::size_t(kBlocks) * m_pad);
  int count[kBlocks] = {};
  for (int b = 0; b < kBlocks; ++b) {
    const int row = (b / kPerRow) * kBlockH, first = (b % kPerRow) * kBlockW;
    if (row >= tile_h || first >= tile_w) continue;
    std::int32_t* const list = sc.lists.data() + std::size_t(b) * m_pad;
    const I r0 = splat<I>(row), r1 = splat<I>(row + kBlockH);
    const I lo = splat<I>(first), hi = splat<I>(first + kBlockW);
    int n = 0;
    for (int j = 0; j < m_pad; j += kLanes) {
      const M rows = m_and(m_lt(load<I>(box_y0 + j), r1), m_gt(load<I>(box_y1 + j), r0));
      const M cols = m_and(m_lt(load<I>(box_x0 + j), hi), m_gt(load<I>(box_x1 + j), lo));
      n += compress_store(list + n, iotai() + j, m_and(rows, cols));
    }
    count[b] = n;
  }

  RenderImagesT<float>& img = *c.img;
  ForwardState<float>& st = *c.st;
  for (int b = 0; b < kBlocks; ++b) {
    const int row0 = (b / kPerRow) * kBlockH, first = (b % kPerRow) * kBlockW;
    if (row0 >= tile_h || first >= tile_w) continue;
    const I col = lane_col + first, row = lane_row + row0;
    const F px = __builtin_convertvector(col + pr.x0, F);
    const F py = __builtin_convertvector(row + pr.y0, F);
    const unsigned all = (1u << kLanes) - 1;
    // Lanes beyond the image never composite.
    M done = m_or(m_ge(col, splat<I>(tile_w)), m_ge(row, splat<I>(tile_h)));
    F tr = splat<F>(1.f), cr{}, cg{}, cb{}, cd{};
    I taken{}, contributors{};
    const std::int32_t* list = sc.lists.data() + std::size_t(b) * m_pad;
    for (int k = 0; k < count[b]; ++k) {
      if (m_bits(done) == all) break;  // the block is saturated
      const int j = list[k];
      const Splat<float>& s = sc.splats[j];
      // Only inside the clip box, as in the backward: the box holds every pixel with alpha
      // >= 1/255, and testing it keeps the two passes in exact agreement.
      const M in_cols = m_and(m_ge(col, splat<I>(box_x0[j])), m_lt(col, splat<I>(box_x1[j])));
      const M in_rows = m_and(m_ge(row, splat<I>(box_y0[j])), m_lt(row, splat<I>(box_y1[j])));
      const M live = m_andnot(done, m_and(in_cols, in_rows));
      const F dx = splat<F>(s.mx) - px, dy = splat<F>(s.my) - py;
      const F power = power_row(splat<F>(s.ca), splat<F>(s.cb), dx, dy, s.cc * dy * dy);
      // (No min_power test: it only spares the scalar loop an exp(), and below it alpha
      // < 1/255 anyway.)
      const F oG = s.opacity * exp_nonpositive(power);
      const F alpha = m_sel(m_lt(oG, splat<F>(R::kMaxAlpha)), oG, splat<F>(R::kMaxAlpha));
      // No branch on cand: a skip would mispredict often and stall on the exp chain;
      // without it, successive splats' arithmetic overlaps.
      const M cand = m_and(live, m_and(m_ngt(power, F{}), m_nlt(alpha, splat<F>(R::kMinAlpha))));
      const F next = tr * (1.f - alpha);
      const M low = m_lt(next, splat<F>(R::kMinTransmittance));
      const M take = m_andnot(low, cand);
      done = m_or(done, m_and(cand, low));
      const F w = m_zero(take, alpha * tr);  // adding 0 elsewhere: no selects
      cr += s.r * w;
      cg += s.g * w;
      cb += s.b * w;
      cd += s.z * w;
      tr = m_sel(take, next, tr);
      taken = m_sel(take, splat<I>(j + 1), taken);
      contributors = m_inc(take, contributors);
      sc.hit[j] |= static_cast<std::uint8_t>(m_any(take));
    }
    for (int l = 0; l < kLanes; ++l) {
      if (col[l] >= tile_w || row[l] >= tile_h) continue;
      const std::size_t p = std::size_t(pr.y0 + row[l]) * c.W + (pr.x0 + col[l]);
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
  std::copy_n(sc.hit.data(), m, c.entry_hit + base);
}
