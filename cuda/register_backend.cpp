// Registers the CUDA backend with render::make_backend (render/backend.hpp). render cannot
// name this library (it sits above render), so a static object does it at load time. The
// object is only linked if this file's object is: link rmgs_cuda whole-archive, through
// the rmgs_render_backends target.
#include <memory>
#include <string>
#include <vector>

#include "cuda/cuda_backend.hpp"
#include "cuda/device_query.hpp"

namespace rmgs::cuda {
namespace {

// "" when a device is usable, else why not (the runtime's words).
// The kernels are built for sm_90 (SASS + PTX), which older GPUs cannot run.
std::string unavailable_reason() {
  const std::vector<DeviceInfo> devices = list_devices();
  if (devices.empty()) {
    const std::string why = no_device_reason();
    return why.empty() ? "no CUDA-capable device" : why;
  }
  const DeviceInfo& d = devices.front();  // the backend uses device 0
  if (d.compute_major < 9)
    return "device 0 (" + d.name + ") has compute capability " + std::to_string(d.compute_major) +
           "." + std::to_string(d.compute_minor) + "; this build has code for 9.0 and newer";
  return "";
}

struct Registrar {
  Registrar() {
    render::register_backend_factory(
        "cuda",
        [](const render::BackendConfig& config) -> std::unique_ptr<render::Backend> {
          return std::make_unique<CudaBackend>(config);
        },
        unavailable_reason);
  }
};

const Registrar registrar;

}  // namespace
}  // namespace rmgs::cuda
