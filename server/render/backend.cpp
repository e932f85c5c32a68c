#include "render/backend.hpp"

#include <map>
#include <mutex>
#include <stdexcept>

#include "core/error.hpp"
#include "render/cpu/cpu_backend.hpp"

namespace rmgs::render {

namespace {

struct Registered {
  BackendFactory make;
  BackendAvailability unavailable_reason;
};

// Function-local statics: registrars in other libraries run during static initialization,
// possibly before this file's globals would be constructed.
std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, Registered>& registry() {
  static std::map<std::string, Registered> r;
  return r;
}

// A copy of the entry for `kind`, or an empty one.
Registered lookup(const std::string& kind) {
  std::lock_guard<std::mutex> lock(registry_mutex());
  const auto it = registry().find(kind);
  return it == registry().end() ? Registered{} : it->second;
}

}  // namespace

void register_backend_factory(const std::string& kind, BackendFactory make,
                              BackendAvailability unavailable_reason) {
  if (kind == "cpu" || kind == "auto")
    throw std::invalid_argument("register_backend_factory: '" + kind + "' is reserved");
  if (!make || !unavailable_reason)
    throw std::invalid_argument("register_backend_factory: empty function for '" + kind + "'");
  std::lock_guard<std::mutex> lock(registry_mutex());
  registry()[kind] = Registered{std::move(make), std::move(unavailable_reason)};
}

bool has_backend_factory(const std::string& kind) {
  return static_cast<bool>(lookup(kind).make);
}

void check_training_view(const TrainingView& v, std::size_t index) {
  v.camera.check();
  const std::size_t px = std::size_t(v.camera.width) * v.camera.height;
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument("train_step: view " + std::to_string(index) + ": " + what);
  };
  if (v.rgb.size() != 3 * px)
    fail("rgb has " + std::to_string(v.rgb.size()) + " values, expected 3 x " + std::to_string(px));
  if (!v.depth.empty() && v.depth.size() != px) fail("depth size does not match the camera");
  if (!v.mask.empty() && v.mask.size() != px) fail("mask size does not match the camera");
}

BackendConfig parse_backend_config(const core::ConfigNode& s) {
  BackendConfig c;
  c.kind = s.get_choice("backend", "auto", {"auto", "cpu", "cuda"});
  c.deterministic = s.get_or<bool>("deterministic", false);
  TrainingConfig& t = c.training;
  if (auto l = s.optional_child("loss")) {
    t.weights.rgb = l->get_in_range<double>("lambda_rgb", t.weights.rgb, 0.0, 100.0);
    t.weights.ssim = l->get_in_range<double>("lambda_ssim", t.weights.ssim, 0.0, 100.0);
    t.weights.depth = l->get_in_range<double>("lambda_depth", t.weights.depth, 0.0, 100.0);
    t.support_alpha = l->get_in_range<double>("support_alpha", t.support_alpha, 0.0, 1.0);
    t.erode_radius_px = l->get_in_range<int>("erode_radius_px", t.erode_radius_px, 0, 64);
  }
  if (auto a = s.optional_child("adam")) {
    auto& A = t.adam;
    const auto lr = [&](const char* key, float& v) {
      v = static_cast<float>(a->get_in_range<double>(key, v, 0.0, 10.0));
    };
    lr("lr_means", A.lr_means);
    lr("lr_log_scales", A.lr_log_scales);
    lr("lr_rotations", A.lr_rotations);
    lr("lr_opacity", A.lr_opacity);
    lr("lr_sh_dc", A.lr_sh_dc);
    lr("lr_sh_rest", A.lr_sh_rest);
    A.beta1 = static_cast<float>(a->get_in_range<double>("beta1", A.beta1, 0.0, 0.999999));
    A.beta2 = static_cast<float>(a->get_in_range<double>("beta2", A.beta2, 0.0, 0.999999999));
    A.eps = static_cast<float>(a->get_in_range<double>("eps", A.eps, 0.0, 1.0));
  }
  if (s.has("background")) {
    const auto b = s.get_fixed_list("background", 3);
    for (int i = 0; i < 3; ++i) {
      if (b[i] < 0 || b[i] > 1) s.fail("background", "components must be in [0, 1]");
      t.background[i] = b[i];
    }
  }
  s.check_no_unknown_keys();
  return c;
}

std::unique_ptr<Backend> make_backend(const BackendConfig& config) {
  if (config.kind != "cpu" && config.kind != "auto" && config.kind != "cuda")
    throw core::ConfigError("render.backend: '" + config.kind + "' is not one of auto, cpu, cuda");
  if (config.kind == "cuda" || config.kind == "auto") {
    const Registered cuda = lookup("cuda");
    if (cuda.make) {
      const std::string why = cuda.unavailable_reason();
      if (why.empty()) return cuda.make(config);
      if (config.kind == "cuda")
        throw core::ConfigError(
            "render.backend: 'cuda' was asked for, but no CUDA device is usable (" + why +
            "); use 'cpu' or 'auto'");
    } else if (config.kind == "cuda") {
      throw core::ConfigError(
          "render.backend: 'cuda' was asked for, but this build has no CUDA render backend "
          "(not built, or the program does not link rmgs_render_backends); use 'cpu' or "
          "'auto'");
    }
  }
  return std::make_unique<cpu::CpuBackend>(config);
}

}  // namespace rmgs::render
