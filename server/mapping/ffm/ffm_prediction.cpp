#include "mapping/ffm/ffm_prediction.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace rmgs::mapping {

std::optional<FfmAttributes> FfmPrediction::sample(double u, double v) const {
  if (width <= 0 || height <= 0) return std::nullopt;
  if (!(u >= 0.0 && v >= 0.0 && u <= width - 1 && v <= height - 1)) return std::nullopt;
  // The left/top neighbour; at the last column/row the pair is (w - 2, w - 1) with weight 1
  // on the last, so the positions u = w - 1 and v = h - 1 are inside.
  const int x0 = std::min(int(std::floor(u)), std::max(width - 2, 0));
  const int y0 = std::min(int(std::floor(v)), std::max(height - 2, 0));
  const int x1 = std::min(x0 + 1, width - 1);
  const int y1 = std::min(y0 + 1, height - 1);
  const float fx = float(u - x0), fy = float(v - y0);
  const std::array<std::size_t, 4> idx{std::size_t(y0) * width + x0, std::size_t(y0) * width + x1,
                                       std::size_t(y1) * width + x0, std::size_t(y1) * width + x1};
  const std::array<float, 4> w{(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  for (const std::size_t i : idx)
    if (!valid[i]) return std::nullopt;

  FfmAttributes a;
  a.scale_ratio.setZero();
  a.quat_wxyz.setZero();
  a.sh_dc.setZero();
  a.sh_rest.assign(std::size_t(sh_rest_count), 0.0f);
  const Eigen::Map<const Eigen::Vector4f> q_first(&quat_wxyz[4 * idx[0]]);
  for (int k = 0; k < 4; ++k) {
    const std::size_t i = idx[k];
    a.scale_ratio += w[k] * Eigen::Map<const Eigen::Vector3f>(&scale_ratio[3 * i]);
    const Eigen::Map<const Eigen::Vector4f> q(&quat_wxyz[4 * i]);
    a.quat_wxyz += (q.dot(q_first) < 0.0f ? -w[k] : w[k]) * q;
    a.opacity += w[k] * opacity[i];
    a.sh_dc += w[k] * Eigen::Map<const Eigen::Vector3f>(&sh_dc[3 * i]);
    for (int j = 0; j < sh_rest_count; ++j)
      a.sh_rest[j] += w[k] * sh_rest[std::size_t(sh_rest_count) * i + j];
  }
  const float n = a.quat_wxyz.norm();
  // Only neighbours at nearly opposite rotations cancel; no rotation is then meaningful.
  if (!(n > 1e-6f)) return std::nullopt;
  a.quat_wxyz /= n;
  return a;
}

}  // namespace rmgs::mapping
