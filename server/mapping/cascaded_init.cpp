#include "mapping/cascaded_init.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace rmgs::mapping {

CascadedInitConfig parse_cascaded_init_config(const core::ConfigNode& s) {
  CascadedInitConfig c;
  // Opacity 0 or 1 would make the logit infinite.
  c.initial_opacity = s.get_in_range<double>("initial_opacity", c.initial_opacity, 1e-4, 1 - 1e-4);
  c.beta_min = s.get_in_range<double>("beta_min", c.beta_min, 1e-3, 100.0);
  c.beta_max = s.get_in_range<double>("beta_max", c.beta_max, 1e-3, 100.0);
  if (c.beta_min > c.beta_max) s.fail("beta_min", "must not exceed beta_max");
  c.sh_degree = s.get_in_range<int>("sh_degree", c.sh_degree, 0, map::kMaxShDegree);
  c.min_scale_m = s.get_in_range<double>("min_scale_m", c.min_scale_m, 1e-9, 1e3);
  c.max_scale_m = s.get_in_range<double>("max_scale_m", c.max_scale_m, 1e-9, 1e3);
  if (c.min_scale_m > c.max_scale_m) s.fail("min_scale_m", "must not exceed max_scale_m");
  c.model_sh_dc = s.get_or<bool>("model_sh_dc", c.model_sh_dc);
  s.check_no_unknown_keys();
  return c;
}

InitVariant parse_init_variant(const std::string& name) {
  if (name == "full") return InitVariant::kFull;
  if (name == "no_ffm") return InitVariant::kNoFfm;
  if (name == "no_pca") return InitVariant::kNoPca;
  if (name == "points") return InitVariant::kPoints;
  throw std::invalid_argument("unknown init variant '" + name +
                              "' (expected full, no_ffm, no_pca or points)");
}

const char* to_string(InitVariant variant) {
  switch (variant) {
    case InitVariant::kFull:
      return "full";
    case InitVariant::kNoFfm:
      return "no_ffm";
    case InitVariant::kNoPca:
      return "no_pca";
    case InitVariant::kPoints:
      return "points";
  }
  return "?";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Where one point lands in one view.
struct Projection {
  bool usable = false;  // in front and inside the image
  double depth = kInf;  // camera z, m
  double u = 0, v = 0;  // pixels
  std::size_t pixel = 0;
};

Projection project(const render::Camera& cam, const Eigen::Vector3d& p_w) {
  Projection pr;
  const Eigen::Vector3d p = cam.T_camera_world * p_w;
  if (!p.allFinite() || !(p.z() > cam.near_m)) return pr;
  pr.u = cam.fx * p.x() / p.z() + cam.cx;
  pr.v = cam.fy * p.y() / p.z() + cam.cy;
  if (!(pr.u >= 0 && pr.u <= cam.width - 1 && pr.v >= 0 && pr.v <= cam.height - 1)) return pr;
  pr.usable = true;
  pr.depth = p.z();
  pr.pixel =
      std::size_t(std::lround(pr.v)) * std::size_t(cam.width) + std::size_t(std::lround(pr.u));
  return pr;
}

double focal(const render::Camera& cam) {
  return 0.5 * (cam.fx + cam.fy);
}

float logit(double p) {
  const double q = std::clamp(p, 1e-6, 1 - 1e-6);
  return float(std::log(q / (1 - q)));
}

// One view's projections plus the z-buffer winner flag per point.
struct ViewPass {
  std::vector<Projection> proj;
  std::vector<std::uint8_t> closest;  // 1: the closest usable point at its pixel
};

ViewPass run_view(const render::Camera& cam, const std::vector<map::WorldPoint>& points) {
  ViewPass pass;
  const std::size_t n = points.size();
  pass.proj.resize(n);
  pass.closest.assign(n, 0);
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> owner(std::size_t(cam.width) * std::size_t(cam.height), kNone);
  for (std::size_t i = 0; i < n; ++i) {
    pass.proj[i] = project(cam, points[i].p);
    if (!pass.proj[i].usable) continue;
    std::size_t& o = owner[pass.proj[i].pixel];
    // Strictly closer replaces: equal depths keep the lower index.
    if (o == kNone || pass.proj[i].depth < pass.proj[o].depth) o = i;
  }
  for (std::size_t o : owner)
    if (o != kNone) pass.closest[o] = 1;
  return pass;
}

Eigen::Vector3f clamp_log_scale(const Eigen::Vector3d& s, const CascadedInitConfig& c) {
  const double lo = std::log(c.min_scale_m), hi = std::log(c.max_scale_m);
  Eigen::Vector3f out;
  for (int k = 0; k < 3; ++k)
    out[k] = float(std::isfinite(s[k]) ? std::clamp(s[k], lo, hi) : lo);
  return out;
}

void check_prediction(const InitView& view, const char* name) {
  view.camera.check();
  if (view.prediction && (view.prediction->width != view.camera.width ||
                          view.prediction->height != view.camera.height))
    throw std::invalid_argument(std::string("cascaded_init: the ") + name +
                                " view's prediction size differs from its camera's");
}

}  // namespace

CascadedInitResult cascaded_init(const std::vector<map::WorldPoint>& points,
                                 const VoxelPcaResult& pca, const InitView& current,
                                 const InitView& previous, const CascadedInitConfig& config,
                                 InitVariant variant) {
  if (pca.points.size() != points.size())
    throw std::invalid_argument("cascaded_init: voxel-PCA result has " +
                                std::to_string(pca.points.size()) + " points, input has " +
                                std::to_string(points.size()));
  check_prediction(current, "current");
  check_prediction(previous, "previous");
  const bool use_model = variant == InitVariant::kFull || variant == InitVariant::kNoPca;
  const bool use_pca = variant == InitVariant::kFull || variant == InitVariant::kNoFfm;

  const std::size_t n = points.size();
  const std::array<const InitView*, 2> views = {&current, &previous};
  const std::array<ViewPass, 2> pass = {run_view(current.camera, points),
                                        run_view(previous.camera, points)};

  CascadedInitResult r;
  r.gaussians = map::Gaussians(config.sh_degree);
  r.gaussians.resize(n);
  r.sources.assign(n, InitSource::kHeuristic);
  const int coeffs = r.gaussians.sh_coeffs();
  std::fill(r.gaussians.sh.begin(), r.gaussians.sh.end(), 0.0f);

  // Model pass first: β needs the number of reliable points the model leaves to PCA.
  std::vector<std::optional<FfmAttributes>> model(n);
  std::vector<int> model_view(n, -1);
  if (use_model) {
    for (std::size_t i = 0; i < n; ++i) {
      double best = kInf;
      for (int v = 0; v < 2; ++v) {
        const Projection& pr = pass[v].proj[i];
        if (!views[v]->prediction || !pass[v].closest[i] || !(pr.depth < best)) continue;
        auto a = views[v]->prediction->sample(pr.u, pr.v);
        if (!a) continue;
        model[i] = std::move(a);
        model_view[i] = v;
        best = pr.depth;
      }
    }
  }
  std::size_t reliable_without_model = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (pca.points[i].m == 1 && !model[i]) ++reliable_without_model;
  const double ratio = n ? double(reliable_without_model) / double(n) : 0.0;
  r.beta = std::clamp(ratio, config.beta_min, config.beta_max);
  const double log_beta = std::log(r.beta);
  const float opacity_const = logit(config.initial_opacity);

  for (std::size_t i = 0; i < n; ++i) {
    const map::WorldPoint& pt = points[i];
    r.gaussians.means[i] = pt.p.cast<float>();
    float* sh = r.gaussians.sh_of(i);
    if (pt.colored)
      for (int c = 0; c < 3; ++c)
        sh[c] = float((pt.rgb[c] / 255.0 - 0.5) / map::kShC0);

    if (model[i]) {
      const FfmAttributes& a = *model[i];
      const render::Camera& cam = views[model_view[i]]->camera;
      const double d = pass[model_view[i]].proj[i].depth;
      // Camera → world: R_wc · R(q).
      const Eigen::Quaterniond q_c(a.quat_wxyz[0], a.quat_wxyz[1], a.quat_wxyz[2], a.quat_wxyz[3]);
      const Eigen::Quaterniond q_w =
          (cam.T_camera_world.rotation().quaternion().conjugate() * q_c.normalized()).normalized();
      r.gaussians.rotations[i] =
          Eigen::Vector4f(float(q_w.w()), float(q_w.x()), float(q_w.y()), float(q_w.z()));
      const Eigen::Vector3d lr = a.scale_ratio.cast<double>().array().log();
      const Eigen::Vector3d log_a = lr.array() - lr.mean();  // geometric mean 1
      r.gaussians.log_scales[i] = clamp_log_scale(log_a.array() + std::log(d / focal(cam)), config);
      r.gaussians.opacity_logits[i] = logit(a.opacity);
      if (config.model_sh_dc || !pt.colored)
        for (int c = 0; c < 3; ++c)
          sh[c] = a.sh_dc[c];
      // PLY f_rest order (channel-major) → coefficient-major storage.
      const int model_rest = int(a.sh_rest.size()) / 3;
      const int shared = std::min(model_rest, coeffs - 1);
      for (int k = 0; k < shared; ++k)
        for (int c = 0; c < 3; ++c)
          sh[(k + 1) * 3 + c] = a.sh_rest[std::size_t(c * model_rest + k)];
      r.sources[i] = InitSource::kModel;
      ++r.model_count;
      continue;
    }

    r.gaussians.opacity_logits[i] = opacity_const;
    if (use_pca && pca.points[i].m == 1) {
      const Eigen::Vector4d& q = pca.points[i].rotation_wxyz;
      r.gaussians.rotations[i] = q.normalized().cast<float>();
      r.gaussians.log_scales[i] =
          clamp_log_scale(pca.points[i].log_scale.array() + log_beta, config);
      r.sources[i] = InitSource::kPca;
      ++r.pca_count;
      continue;
    }

    // Heuristic: depth in the closer usable view, else distance to the nearer camera.
    double d = kInf, f = focal(current.camera);
    for (int v = 0; v < 2; ++v)
      if (pass[v].proj[i].usable && pass[v].proj[i].depth < d) {
        d = pass[v].proj[i].depth;
        f = focal(views[v]->camera);
      }
    if (!std::isfinite(d))
      for (int v = 0; v < 2; ++v) {
        const render::Camera& cam = views[v]->camera;
        const Eigen::Vector3d centre = cam.T_camera_world.inverse().translation();
        const double dist = (pt.p - centre).norm();
        if (dist < d) d = dist, f = focal(cam);
      }
    const double s = std::log(d / f);
    r.gaussians.rotations[i] = Eigen::Vector4f(1, 0, 0, 0);
    r.gaussians.log_scales[i] = clamp_log_scale(Eigen::Vector3d::Constant(s), config);
    ++r.heuristic_count;
  }
  return r;
}

}  // namespace rmgs::mapping
