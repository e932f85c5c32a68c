// Binary mask erosion (image_view.hpp).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "render/image_view.hpp"

namespace rmgs::render {

namespace {

// Square: erosion by a (2r+1)² square is a 1D erosion along rows, then along columns.
// Each 1D pass keeps the length of the run of inside pixels ending at each position; a
// pixel survives iff the run ending r pixels further on covers 2r+1 pixels (and that
// position is inside the image: beyond the border is outside).
std::vector<std::uint8_t> erode_square(const std::vector<std::uint8_t>& in, int W, int H, int r) {
  const int span = 2 * r + 1;
  std::vector<std::uint8_t> rows(in.size(), 0), out(in.size(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& rr) {
    for (int v = rr.begin(); v < rr.end(); ++v) {
      const std::uint8_t* src = in.data() + std::size_t(v) * W;
      std::uint8_t* dst = rows.data() + std::size_t(v) * W;
      int run = 0;
      for (int t = 0; t < W; ++t) {
        run = src[t] ? run + 1 : 0;
        if (t - r >= 0) dst[t - r] = run >= span;
      }
      // The last r pixels stay 0: their window reaches beyond the right border.
    }
  });
  // Columns: the same run counter, per column, swept down the rows (vectorizes over u).
  std::vector<int> run(W, 0);
  for (int t = 0; t < H; ++t) {
    const std::uint8_t* src = rows.data() + std::size_t(t) * W;
    for (int u = 0; u < W; ++u)
      run[u] = src[u] ? run[u] + 1 : 0;
    if (t - r < 0) continue;
    std::uint8_t* dst = out.data() + std::size_t(t - r) * W;
    for (int u = 0; u < W; ++u)
      dst[u] = run[u] >= span;
  }
  return out;
}

// Disk: for each row offset dy the disk covers |dx| <= hw[dy]; a pixel survives iff each
// of those row segments lies inside the image and holds no outside pixel (per-row prefix
// counts of outside pixels answer that in O(1)).
std::vector<std::uint8_t> erode_disk(const std::vector<std::uint8_t>& in, int W, int H, int r) {
  std::vector<int> hw(2 * r + 1);
  for (int dy = -r; dy <= r; ++dy) {
    int h = 0;
    while ((h + 1) * (h + 1) + dy * dy <= r * r)
      ++h;
    hw[dy + r] = h;
  }
  const std::size_t stride = std::size_t(W) + 1;
  std::vector<int> zeros(stride * H, 0);  // zeros[v * stride + u]: outside pixels in [0, u)
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& rr) {
    for (int v = rr.begin(); v < rr.end(); ++v) {
      int* z = zeros.data() + v * stride;
      const std::uint8_t* src = in.data() + std::size_t(v) * W;
      for (int u = 0; u < W; ++u)
        z[u + 1] = z[u] + (src[u] ? 0 : 1);
    }
  });
  std::vector<std::uint8_t> out(in.size(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(r, H - r, 8), [&](const tbb::blocked_range<int>& rr) {
    for (int v = rr.begin(); v < rr.end(); ++v) {
      for (int u = r; u < W - r; ++u) {  // nearer the border the disk leaves the image
        bool keep = true;
        for (int dy = -r; dy <= r && keep; ++dy) {
          const int* z = zeros.data() + (v + dy) * stride;
          const int h = hw[dy + r];
          keep = z[u + h + 1] == z[u - h];
        }
        out[std::size_t(v) * W + u] = keep;
      }
    }
  });
  return out;
}

}  // namespace

std::vector<std::uint8_t> erode_mask(const MaskView& mask, int radius, Structuring shape) {
  const int W = mask.width, H = mask.height;
  if (W < 0 || H < 0)
    throw std::invalid_argument("erode_mask: negative size " + std::to_string(W) + "x" +
                                std::to_string(H));
  const std::size_t n = std::size_t(W) * std::size_t(H);
  std::vector<std::uint8_t> in(n);
  for (std::size_t p = 0; p < n; ++p)
    in[p] = mask.inside(p) ? 1 : 0;
  if (radius <= 0) return in;
  if (2 * radius + 1 > W || 2 * radius + 1 > H) return std::vector<std::uint8_t>(n, 0);
  return shape == Structuring::kSquare ? erode_square(in, W, H, radius)
                                       : erode_disk(in, W, H, radius);
}

}  // namespace rmgs::render
