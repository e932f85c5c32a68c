// The CUDA Backend (cuda_backend.hpp): the CPU backend's operations (render/cpu/
// cpu_backend.cpp) with the state in device memory.
#include "cuda/cuda_backend.hpp"

#include <cuda_runtime.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cuda/device_gaussians_io.hpp"
#include "cuda/map_ops.hpp"

namespace rmgs::cuda {
namespace {

void check_grad_size(std::size_t got, std::size_t want, const char* what) {
  if (got != 0 && got != want)
    throw std::invalid_argument(std::string("render::cuda::backward: dL/d") + what + " has " +
                                std::to_string(got) + " values, expected " + std::to_string(want) +
                                " (or none)");
}

// Zeroes elements [from, size) of a buffer.
template <class T>
void zero_tail(DeviceBuffer<T>& b, std::size_t from) {
  if (b.size() > from)
    RMGS_CUDA_CHECK(cudaMemset(b.data() + from, 0, (b.size() - from) * sizeof(T)));
}

void zero_from(DeviceGaussians& g, std::size_t first) {
  const std::size_t k3 = std::size_t(g.sh_coeffs()) * 3;
  zero_tail(g.means, 3 * first);
  zero_tail(g.log_scales, 3 * first);
  zero_tail(g.rotations, 4 * first);
  zero_tail(g.opacity, first);
  zero_tail(g.sh, k3 * first);
}

// Keeps the rows of `g` flagged in keep (device).
void compact(DeviceGaussians& g, std::size_t n, const std::uint8_t* keep,
             const std::uint32_t* index, std::size_t kept) {
  compact_rows(g.means, n, 3, keep, index, kept);
  compact_rows(g.log_scales, n, 3, keep, index, kept);
  compact_rows(g.rotations, n, 4, keep, index, kept);
  compact_rows(g.opacity, n, 1, keep, index, kept);
  compact_rows(g.sh, n, g.sh_coeffs() * 3, keep, index, kept);
  g.n = kept;
}

// RMGS_CUDA_TIMING=1: render() and render_gradients() print the device time of their GPU
// work (projection to gradients, without the host <-> device copies of images and
// gradients that the Backend interface implies) to stderr. cuda/check.sh uses it to compare
// the rasterizer itself with the 4 ms target.
bool timing_enabled() {
  static const bool on = [] {
    const char* e = std::getenv("RMGS_CUDA_TIMING");
    return e != nullptr && *e != '\0' && *e != '0';
  }();
  return on;
}

// Events around the timed region; prints on stop(). Inactive when timing is off.
class DeviceTimer {
 public:
  DeviceTimer() : on_(timing_enabled()) {
    if (!on_) return;
    RMGS_CUDA_CHECK(cudaEventCreate(&start_));
    RMGS_CUDA_CHECK(cudaEventCreate(&stop_));
    RMGS_CUDA_CHECK(cudaEventRecord(start_));
  }
  ~DeviceTimer() {
    if (!on_) return;
    cudaEventDestroy(start_);
    cudaEventDestroy(stop_);
  }
  DeviceTimer(const DeviceTimer&) = delete;
  DeviceTimer& operator=(const DeviceTimer&) = delete;
  void stop(const char* what, std::size_t n, int w, int h) {
    if (!on_) return;
    RMGS_CUDA_CHECK(cudaEventRecord(stop_));
    RMGS_CUDA_CHECK(cudaEventSynchronize(stop_));
    float ms = 0;
    RMGS_CUDA_CHECK(cudaEventElapsedTime(&ms, start_, stop_));
    std::fprintf(stderr, "rmgs-cuda-timing: %s n=%zu image=%dx%d device_ms=%.3f\n", what, n, w, h,
                 ms);
  }

 private:
  bool on_;
  cudaEvent_t start_{}, stop_{};
};

}  // namespace

CudaBackend::CudaBackend(const render::BackendConfig& config) : config_(config) {
  RMGS_CUDA_CHECK(cudaSetDevice(0));
  RMGS_CUDA_CHECK(cudaFree(nullptr));  // create the context now, not inside the first call
  for (int c = 0; c < 3; ++c)
    background_[c] = float(config.training.background[c]);
}

void CudaBackend::add(const map::Gaussians& g, std::uint32_t segment) {
  g.check_consistent();
  if (g.size() == 0) return;
  if (!degree_fixed_) {
    params_ = DeviceGaussians{};
    params_.sh_degree = g.sh_degree;
    adam_.m = DeviceGaussians{};
    adam_.m.sh_degree = g.sh_degree;
    adam_.v = DeviceGaussians{};
    adam_.v.sh_degree = g.sh_degree;
    degree_fixed_ = true;
  }
  if (g.sh_degree != params_.sh_degree)
    throw std::invalid_argument("Backend::add: SH degree " + std::to_string(g.sh_degree) +
                                " into a map of degree " + std::to_string(params_.sh_degree));
  const std::size_t old = params_.n, m = g.size(), total = old + m;
  params_.resize(total, true);
  upload_at(params_, old, g);
  adam_.m.resize(total, true);
  adam_.v.resize(total, true);
  zero_from(adam_.m, old);
  zero_from(adam_.v, old);
  adam_.steps.grow_keep(total);
  zero_tail(adam_.steps, old);
  const std::vector<std::uint32_t> seg(m, segment);
  segment_.grow_keep(total);
  segment_.upload_at(old, seg.data(), m);
  const std::vector<std::uint8_t> fr(m, frozen_segments_.count(segment) ? 1 : 0);
  frozen_.grow_keep(total);
  frozen_.upload_at(old, fr.data(), m);
}

void CudaBackend::remove(const std::vector<std::uint8_t>& remove) {
  const std::size_t n = size();
  if (remove.size() != n)
    throw std::invalid_argument("Backend::remove: mask of " + std::to_string(remove.size()) +
                                " for " + std::to_string(n) + " Gaussians");
  if (n == 0) return;
  std::vector<std::uint8_t> keep(n);
  for (std::size_t i = 0; i < n; ++i)
    keep[i] = remove[i] ? 0 : 1;
  DeviceBuffer<std::uint8_t> keep_d;
  keep_d.upload(keep);
  const std::size_t kept = keep_indices(keep_d.data(), n, index_, temp_);
  compact(params_, n, keep_d.data(), index_.data(), kept);
  compact(adam_.m, n, keep_d.data(), index_.data(), kept);
  compact(adam_.v, n, keep_d.data(), index_.data(), kept);
  compact_rows(adam_.steps, n, 1, keep_d.data(), index_.data(), kept);
  compact_rows(segment_, n, 1, keep_d.data(), index_.data(), kept);
  compact_rows(frozen_, n, 1, keep_d.data(), index_.data(), kept);
}

void CudaBackend::transform_segment(std::uint32_t segment, const core::SE3& T) {
  const Eigen::Matrix3f R = T.rotation().matrix().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const Eigen::Quaternionf q = T.rotation().quaternion().cast<float>();
  float Rr[9], tt[3] = {t.x(), t.y(), t.z()}, qq[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      Rr[3 * r + c] = R(r, c);
  cuda::transform_segment(params_, segment_.data(), segment, Rr, tt, qq);
}

void CudaBackend::set_segment_frozen(std::uint32_t segment, bool frozen) {
  if (frozen)
    frozen_segments_.insert(segment);
  else
    frozen_segments_.erase(segment);
  set_frozen(frozen_.data(), segment_.data(), size(), segment, frozen ? 1 : 0);
}

void CudaBackend::forward(const ViewParams& view) {
  project(params_, view, proj_);
  bin_tiles(proj_, size(), view, bins_);
  composite_forward(proj_, size(), bins_, view, background_, frame_);
}

render::RenderImages CudaBackend::download_images() const {
  render::RenderImages img;
  img.width = frame_.width;
  img.height = frame_.height;
  img.rgb = frame_.rgb.to_host();
  img.depth = frame_.depth.to_host();
  img.alpha = frame_.alpha.to_host();
  img.contributors = frame_.contributors.to_host();
  img.visible = frame_.visible.to_host();
  const std::vector<std::int32_t> radii = proj_.radii.to_host();
  img.radius_px.assign(radii.begin(), radii.end());
  return img;
}

void CudaBackend::backward(const ViewParams& view, const float* dl_rgb, const float* dl_depth,
                           const float* dl_alpha, float* means2d) {
  screen_grads_.resize(size() * kNumScreenGrads);
  screen_grads_.zero();
  composite_backward(proj_, size(), bins_, view, background_, frame_, dl_rgb, dl_depth, dl_alpha,
                     screen_grads_.data(), config_.deterministic ? &fixed_order_ : nullptr);
  project_backward(params_, view, proj_, screen_grads_.data(), grads_, means2d);
}

render::RenderImages CudaBackend::render(const render::Camera& camera) {
  const ViewParams view = make_view(camera);
  DeviceTimer timer;
  forward(view);
  timer.stop("render", size(), view.width, view.height);
  return download_images();
}

void CudaBackend::render_gradients(const render::Camera& camera, const render::ImageGrads& dL,
                                   render::GaussianGrads& out, render::RenderImages* images) {
  const ViewParams view = make_view(camera);
  const std::size_t npix = std::size_t(camera.width) * camera.height, n = size();
  check_grad_size(dL.rgb.size(), 3 * npix, "rgb");
  check_grad_size(dL.depth.size(), npix, "depth");
  check_grad_size(dL.alpha.size(), npix, "alpha");
  if (!dL.rgb.empty()) dl_rgb_.upload(dL.rgb);
  if (!dL.depth.empty()) dl_depth_.upload(dL.depth);
  if (!dL.alpha.empty()) dl_alpha_.upload(dL.alpha);
  DeviceTimer timer;
  forward(view);
  grads_.sh_degree = params_.sh_degree;
  grads_.resize(n, false);
  grads_.zero();
  means2d_grads_.resize(2 * n);
  means2d_grads_.zero();
  backward(view, dL.rgb.empty() ? nullptr : dl_rgb_.data(),
           dL.depth.empty() ? nullptr : dl_depth_.data(),
           dL.alpha.empty() ? nullptr : dl_alpha_.data(), means2d_grads_.data());
  timer.stop("render_gradients", n, view.width, view.height);
  download(grads_, out.params);
  out.means2d.resize(n);
  means2d_grads_.download(floats(out.means2d), 2 * n);
  if (images) *images = download_images();
}

render::TrainStepStats CudaBackend::train_step(
    const std::vector<const render::TrainingView*>& views) {
  render::TrainStepStats stats;
  for (std::size_t i = 0; i < views.size(); ++i)
    render::check_training_view(*views[i], i);
  const std::size_t n = size();
  if (views.empty() || n == 0) return stats;
  const render::TrainingConfig& tc = config_.training;
  grads_.sh_degree = params_.sh_degree;
  grads_.resize(n, false);
  grads_.zero();
  visible_any_.resize(n);
  visible_any_.zero();
  const float view_weight = 1.0f / static_cast<float>(views.size());
  for (const render::TrainingView* v : views) {
    const ViewParams view = make_view(v->camera);
    const int w = view.width, h = view.height;
    const std::size_t npix = std::size_t(w) * h;
    forward(view);
    target_rgb_.upload(v->rgb);
    const bool depth = !v->depth.empty() && tc.weights.depth > 0;
    if (depth) target_depth_.upload(v->depth);
    if (!v->mask.empty()) view_mask_.upload(v->mask);
    // M_int = Erode(M_geo ∩ view mask): supervise only where the map already has support.
    support_.resize(npix);
    mask_.resize(npix);
    support_mask(frame_.alpha.data(), v->mask.empty() ? nullptr : view_mask_.data(),
                 tc.support_alpha, w, h, support_.data());
    erode_disk(support_.data(), w, h, tc.erode_radius_px, mask_.data());
    dl_rgb_.resize(3 * npix);
    dl_rgb_.zero();
    if (depth) {
      dl_depth_.resize(npix);
      dl_depth_.zero();
    }
    std::size_t masked = 0;
    const render::LossTerms terms = combined_loss(
        frame_.rgb.data(), target_rgb_.data(), depth ? frame_.depth.data() : nullptr,
        depth ? target_depth_.data() : nullptr, mask_.data(), w, h, tc.weights, view_weight,
        dl_rgb_.data(), depth ? dl_depth_.data() : nullptr, loss_, &masked);
    stats.masked_pixels += masked;
    stats.loss += terms.total * view_weight;
    backward(view, dl_rgb_.data(), depth ? dl_depth_.data() : nullptr, nullptr, nullptr);
    or_into(visible_any_.data(), frame_.visible.data(), n);
  }
  update_.resize(n);
  stats.visible = update_mask(visible_any_.data(), frozen_.data(), n, update_.data(), counter_);
  const render::AdamConfig& A = tc.adam;
  const AdamHyper hyper{A.lr_means,   A.lr_log_scales, A.lr_rotations, A.lr_opacity, A.lr_sh_dc,
                        A.lr_sh_rest, A.beta1,         A.beta2,        A.eps};
  stats.updated = sparse_adam_step(params_, grads_, update_.data(), adam_, hyper).updated;
  stats.views = views.size();
  return stats;
}

map::Gaussians CudaBackend::snapshot() const {
  map::Gaussians out;
  download(params_, out);
  return out;
}

std::vector<std::uint32_t> CudaBackend::segment_ids() const {
  return segment_.to_host();
}

}  // namespace rmgs::cuda
