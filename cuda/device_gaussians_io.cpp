#include "cuda/device_gaussians_io.hpp"

namespace rmgs::cuda {

// The device arrays hold exactly the host vectors' bytes (no padding in these Eigen types).
static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float));
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
static_assert(sizeof(Eigen::Vector4f) == 4 * sizeof(float));

void upload_at(DeviceGaussians& d, std::size_t first, const map::Gaussians& g) {
  const std::size_t m = g.size(), k3 = std::size_t(d.sh_coeffs()) * 3;
  d.means.upload_at(3 * first, floats(g.means), 3 * m);
  d.log_scales.upload_at(3 * first, floats(g.log_scales), 3 * m);
  d.rotations.upload_at(4 * first, floats(g.rotations), 4 * m);
  d.opacity.upload_at(first, g.opacity_logits.data(), m);
  d.sh.upload_at(k3 * first, g.sh.data(), k3 * m);
}

void download(const DeviceGaussians& d, map::Gaussians& out) {
  if (out.sh_degree != d.sh_degree) out = map::Gaussians(d.sh_degree);
  out.resize(d.n);
  d.means.download(floats(out.means), 3 * d.n);
  d.log_scales.download(floats(out.log_scales), 3 * d.n);
  d.rotations.download(floats(out.rotations), 4 * d.n);
  d.opacity.download(out.opacity_logits.data(), d.n);
  d.sh.download(out.sh.data(), out.sh.size());
}

}  // namespace rmgs::cuda
