// Internal to forward.cpp: the float tile kernel of the forward pass, for the instruction
// set of the namespace that includes it (simd.hpp says how; the including namespace
// declares F, I and kLanes and includes simd_ops.inl first). No include guard: included once per
// instruction set.

// Composites tile `tile` pixel-major (see FwdScratchF) into c.img and c.st, and marks the
// list entries some pixel took in c.used and c.entry_hit.
void fwd_tile(const FwdTileF& c, int tile, FwdScratchF& sc) {
  using R = Rules<float>;
  constexpr int kPerRow = kTileSize / kLanes;
  constexpr int kBlocks = kTileSize * kPerRow;
  const TileBins& bins = *c.bins;
  const int m = detail::gather_tile(*c.splats, bins, tile, sc.splats);
  const std::uint32_t base = bins.tile_offsets[tile];
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  const int tile_w = pr.x1 - pr.x0;

  // The splats' clip boxes, tile-relative, as four arrays of m_pad (padding: empty boxes).
  // Grown only (a resize down and up again would zero-fill the difference each tile).
  const int m_pad = (m + kLanes - 1) / kLanes * kLanes;
  if (sc.boxes.size() < 4 * std::size_t(m_pad)) sc.boxes.resize(8 * std::size_t(m_pad));
  std::int32_t* const box_x0 = sc.boxes.data();
  std::int32_t* const box_x1 = box_x0 + m_pad;
  std::int32_t* const box_y0 = box_x1 + m_pad;
  std::int32_t* const box_y1 = box_y0 + m_pad;
  for (int j = 0; j < m; ++j) {
    const detail::PixelRange box = clip_box_k(pr, sc.splats[j]);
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
    const int row = b / kPerRow, first = (b % kPerRow) * kLanes;
    if (pr.y0 + row >= pr.y1 || first >= tile_w) continue;
    std::int32_t* const list = sc.lists.data() + std::size_t(b) * m_pad;
    const I r = splat<I>(row), lo = splat<I>(first), hi = splat<I>(first + kLanes);
    int n = 0;
    for (int j = 0; j < m_pad; j += kLanes) {
      const M rows = m_and(m_ge(r, load<I>(box_y0 + j)), m_lt(r, load<I>(box_y1 + j)));
      const M cols = m_and(m_lt(load<I>(box_x0 + j), hi), m_gt(load<I>(box_x1 + j), lo));
      n += compress_store(list + n, iotai() + j, m_and(rows, cols));
    }
    count[b] = n;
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
    M done = m_ge(col, splat<I>(tile_w));  // lanes beyond the image never composite
    F tr = splat<F>(1.f), cr{}, cg{}, cb{}, cd{};
    I taken{}, contributors{};
    const std::int32_t* list = sc.lists.data() + std::size_t(b) * m_pad;
    for (int k = 0; k < count[b]; ++k) {
      if (m_bits(done) == all) break;  // the block is saturated
      const int j = list[k];
      const Splat<float>& s = sc.splats[j];
      const M live =
          m_andnot(done, m_and(m_ge(col, splat<I>(box_x0[j])), m_lt(col, splat<I>(box_x1[j]))));
      const float dys = s.my - pyf;
      const F dx = splat<F>(s.mx) - px;
      const F power =
          power_row(splat<F>(s.ca), splat<F>(s.cb), dx, splat<F>(dys), s.cc * dys * dys);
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
  std::copy_n(sc.hit.data(), m, c.entry_hit + base);
}
