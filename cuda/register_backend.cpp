// Registers the CUDA backend with render::make_backend (render/backend.hpp). render cannot
// name this library (it sits above render), so a static object does it at load time. The
// object is only linked if this file's object is: link rmgs_cuda whole-archive, through
// the rmgs_render_backends target.
#include <memory>

#include "cuda/cuda_backend.hpp"
#include "cuda/device_query.hpp"

namespace rmgs::cuda {
namespace {

struct Registrar {
  Registrar() {
    render::register_backend_factory(
        "cuda",
        [](const render::BackendConfig& config) -> std::unique_ptr<render::Backend> {
          return std::make_unique<CudaBackend>(config);
        },
        unusable_reason);
  }
};

const Registrar registrar;

}  // namespace
}  // namespace rmgs::cuda
