#include "render/cpu/cpu_backend.hpp"

#include <stdexcept>
#include <string>

namespace rmgs::render::cpu {
namespace {

// dst += src, element by element (same sizes).
template <class V>
void add_into(std::vector<V>& dst, const std::vector<V>& src) {
  for (std::size_t i = 0; i < dst.size(); ++i)
    dst[i] += src[i];
}

}  // namespace

CpuBackend::CpuBackend(const BackendConfig& config) : config_(config), adam_(config.training.adam) {
  raster_.background = config.training.background;
  raster_.deterministic = config.deterministic;
}

void CpuBackend::add(const map::Gaussians& g, std::uint32_t segment) {
  g.check_consistent();
  if (g.size() == 0) return;
  if (!degree_fixed_) {
    params_ = map::Gaussians(g.sh_degree);
    adam_ = SparseAdam(config_.training.adam, g.sh_degree, 0);
    degree_fixed_ = true;
  }
  if (g.sh_degree != params_.sh_degree)
    throw std::invalid_argument("Backend::add: SH degree " + std::to_string(g.sh_degree) +
                                " into a map of degree " + std::to_string(params_.sh_degree));
  params_.append(g);
  adam_.append(g.size());
  segment_.insert(segment_.end(), g.size(), segment);
  frozen_.insert(frozen_.end(), g.size(), frozen_segments_.count(segment) ? 1 : 0);
}

void CpuBackend::remove(const std::vector<std::uint8_t>& remove) {
  if (remove.size() != size())
    throw std::invalid_argument("Backend::remove: mask of " + std::to_string(remove.size()) +
                                " for " + std::to_string(size()) + " Gaussians");
  std::vector<std::uint8_t> keep(remove.size());
  for (std::size_t i = 0; i < keep.size(); ++i)
    keep[i] = remove[i] ? 0 : 1;
  params_.keep_if(keep);
  adam_.keep_if(keep);
  std::size_t j = 0;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) {
      segment_[j] = segment_[i];
      frozen_[j] = frozen_[i];
      ++j;
    }
  segment_.resize(j);
  frozen_.resize(j);
}

void CpuBackend::transform_segment(std::uint32_t segment, const core::SE3& T) {
  const Eigen::Matrix3f R = T.rotation().matrix().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const Eigen::Quaternionf qT = T.rotation().quaternion().cast<float>();
  for (std::size_t i = 0; i < size(); ++i) {
    if (segment_[i] != segment) continue;
    params_.means[i] = R * params_.means[i] + t;
    const Eigen::Vector4f& r = params_.rotations[i];
    const Eigen::Quaternionf q = qT * Eigen::Quaternionf(r[0], r[1], r[2], r[3]);
    params_.rotations[i] = Eigen::Vector4f(q.w(), q.x(), q.y(), q.z());
  }
}

void CpuBackend::set_segment_frozen(std::uint32_t segment, bool frozen) {
  if (frozen)
    frozen_segments_.insert(segment);
  else
    frozen_segments_.erase(segment);
  for (std::size_t i = 0; i < size(); ++i)
    if (segment_[i] == segment) frozen_[i] = frozen ? 1 : 0;
}

RenderImages CpuBackend::render(const Camera& camera) {
  return forward(params_, camera, raster_, &state_);  // the state's buffers are reused
}

void CpuBackend::render_gradients(const Camera& camera, const ImageGrads& dL_dimages,
                                  GaussianGrads& out, RenderImages* images) {
  forward_into(params_, camera, raster_, &state_, images ? *images : images_);
  backward(params_, camera, raster_, state_, dL_dimages, out, &backward_scratch_);
}

TrainStepStats CpuBackend::train_step(const std::vector<const TrainingView*>& views) {
  TrainStepStats stats;
  for (std::size_t i = 0; i < views.size(); ++i)
    check_training_view(*views[i], i);
  if (views.empty() || size() == 0) return stats;
  const TrainingConfig& tc = config_.training;
  map::Gaussians total(params_.sh_degree);
  total.resize(size());
  std::fill(total.rotations.begin(), total.rotations.end(), Eigen::Vector4f::Zero());
  std::vector<std::uint8_t> visible(size(), 0);
  const float view_weight = 1.0f / static_cast<float>(views.size());
  for (const TrainingView* v : views) {
    const Camera& cam = v->camera;
    const int w = cam.width, h = cam.height;
    forward_into(params_, cam, raster_, &state_, images_);
    const RenderImages& img = images_;
    // M_int = Erode(M_geo ∩ view mask): supervise only where the map already has support.
    std::vector<std::uint8_t> support(img.alpha.size());
    for (std::size_t p = 0; p < support.size(); ++p)
      support[p] = img.alpha[p] > tc.support_alpha && (v->mask.empty() || v->mask[p]);
    const std::vector<std::uint8_t> mask =
        erode_mask(MaskView(support, w, h), tc.erode_radius_px, Structuring::kDisk);
    for (std::uint8_t m : mask)
      stats.masked_pixels += m;
    ImageGrads dL;
    dL.rgb.assign(img.rgb.size(), 0.f);
    const bool depth = !v->depth.empty() && tc.weights.depth > 0;
    if (depth) dL.depth.assign(img.depth.size(), 0.f);
    const LossTerms terms =
        combined_loss(ImageView(img.rgb, w, h, 3), ImageView(v->rgb, w, h, 3),
                      depth ? ImageView(img.depth, w, h, 1) : ImageView(),
                      depth ? ImageView(v->depth, w, h, 1) : ImageView(), MaskView(mask, w, h),
                      tc.weights, dL.rgb.data(), depth ? dL.depth.data() : nullptr, view_weight);
    stats.loss += terms.total * view_weight;
    GaussianGrads& g = view_grads_;
    backward(params_, cam, raster_, state_, dL, g, &backward_scratch_);
    add_into(total.means, g.params.means);
    add_into(total.log_scales, g.params.log_scales);
    add_into(total.rotations, g.params.rotations);
    add_into(total.opacity_logits, g.params.opacity_logits);
    add_into(total.sh, g.params.sh);
    for (std::size_t i = 0; i < visible.size(); ++i)
      visible[i] |= img.visible[i];
  }
  std::vector<std::uint8_t> update(size());
  for (std::size_t i = 0; i < update.size(); ++i) {
    update[i] = visible[i] && !frozen_[i];
    stats.visible += visible[i];
  }
  stats.updated = adam_.step(params_, total, update).updated;
  stats.views = views.size();
  return stats;
}

}  // namespace rmgs::render::cpu
