// The seam between the mapping logic and the number crunching (DESIGN.md §5). A Backend
// owns the optimization state of one Gaussian map — parameters, Adam moments, segment
// tags, frozen flags — in its own memory (host for CPU, device for CUDA), and is driven in
// whole operations. One thread (the map actor) calls it; it is not thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/config_node.hpp"
#include "core/se3.hpp"
#include "map/gaussians.hpp"
#include "render/camera.hpp"
#include "render/images.hpp"
#include "render/training_config.hpp"

namespace rmgs::render {

// One supervised view: an undistorted keyframe image and, optionally, its LiDAR depth.
struct TrainingView {
  Camera camera;
  std::vector<float> rgb;          // target, linear [0, 1], 3 per pixel, row-major
  std::vector<float> depth;        // target depth (camera z, m), 0 = no measurement; may be empty
  std::vector<std::uint8_t> mask;  // pixels allowed to supervise (non-zero); empty = all
};

// Throws std::invalid_argument naming view `index` when its images do not match its camera
// (rgb 3 per pixel; depth and mask, when given, 1 per pixel) or the camera is invalid.
void check_training_view(const TrainingView& v, std::size_t index);

struct TrainStepStats {
  double loss = 0;  // mean over the views of the weighted loss
  std::size_t views = 0;
  std::size_t visible = 0;        // Gaussians that touched a pixel in some view
  std::size_t updated = 0;        // visible and not frozen: the ones Adam moved
  std::size_t masked_pixels = 0;  // supervised pixels over all views (after erosion)
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  virtual std::size_t size() const = 0;

  // Appends Gaussians tagged with `segment`; they start trainable with zero Adam state.
  // Throws std::invalid_argument if their SH degree differs from the map's (the first
  // add fixes it) or their arrays are inconsistent.
  virtual void add(const map::Gaussians& g, std::uint32_t segment) = 0;
  // Removes every Gaussian with remove[i] != 0, and its optimizer state.
  virtual void remove(const std::vector<std::uint8_t>& remove) = 0;
  // Moves a segment rigidly: mean p → T p, rotation q → q_T ⊗ q (scales and colours keep).
  virtual void transform_segment(std::uint32_t segment, const core::SE3& T) = 0;
  // Frozen Gaussians render but are never updated.
  virtual void set_segment_frozen(std::uint32_t segment, bool frozen) = 0;

  virtual RenderImages render(const Camera& camera) = 0;
  // Forward, then backward of a caller-given dL/d(images): the gradients with respect to
  // the current Gaussians (all of them, frozen or not), into `out` (overwritten; a caller
  // that passes the same `out` again lets its storage be reused). For parity tests between
  // backends and for benchmarks; `images`, when given, receives the forward result.
  virtual void render_gradients(const Camera& camera, const ImageGrads& dL_dimages,
                                GaussianGrads& out, RenderImages* images = nullptr) = 0;
  // Forward, masked loss, backward for every view, then one sparse Adam step on the
  // Gaussians visible in any view and not frozen. Throws std::invalid_argument on a view
  // whose image sizes do not match its camera.
  virtual TrainStepStats train_step(const std::vector<const TrainingView*>& views) = 0;

  // Copies of the current parameters and of the segment tag of each Gaussian.
  virtual map::Gaussians snapshot() const = 0;
  virtual std::vector<std::uint32_t> segment_ids() const = 0;
};

// `render:` section of a config: backend kind and training settings.
struct BackendConfig {
  std::string kind = "auto";   // auto | cpu | cuda
  bool deterministic = false;  // fixed reduction order (tests); slower
  TrainingConfig training;
};

// Reads the keys of a `render` section and checks it has no others.
BackendConfig parse_backend_config(const core::ConfigNode& section);

// kind "cpu" → the CPU reference backend; "auto" → CUDA when a CUDA factory is registered
// and reports a usable device, else CPU; "cuda" → CUDA, or core::ConfigError saying why it
// is unavailable (not built / not linked, or no device, with the runtime's reason).
std::unique_ptr<Backend> make_backend(const BackendConfig& config);

// Registry of backends built outside this library. render must not depend on cuda/
// (DESIGN.md §3: cuda depends on render), so the CUDA library registers itself: a static
// registrar object in one of its translation units calls register_backend_factory() during
// static initialization. Static archives drop object files nobody references, so a
// consumer must link such a library whole-archive; the CMake target rmgs_render_backends
// does that (link it to get every backend this build has).
//
// `make` builds the backend; `unavailable_reason` returns "" when the backend can be used
// now (e.g. a device is present), else a human-readable reason (e.g. the CUDA runtime's
// error string). Registering a kind again replaces the earlier entry; "cpu" and "auto"
// are reserved (std::invalid_argument). Thread-safe; may be called before main().
using BackendFactory = std::function<std::unique_ptr<Backend>(const BackendConfig&)>;
using BackendAvailability = std::function<std::string()>;
void register_backend_factory(const std::string& kind, BackendFactory make,
                              BackendAvailability unavailable_reason);
// Whether a factory for `kind` is registered (whether or not it is usable right now).
bool has_backend_factory(const std::string& kind);

}  // namespace rmgs::render
