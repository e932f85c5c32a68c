// Backend selection with the CUDA library linked: these run on every machine.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "cuda_test_util.hpp"

namespace rmgs::cuda::test {
namespace {

TEST(CudaRegistry, CudaFactoryIsRegisteredWhenLinked) {
  EXPECT_TRUE(render::has_backend_factory("cuda"))
      << "rmgs_cuda linked through rmgs_render_backends must register 'cuda'";
  EXPECT_FALSE(render::has_backend_factory("vulkan"));
}

TEST(CudaRegistry, ReservedKindsCannotBeRegistered) {
  const auto make = [](const render::BackendConfig&) -> std::unique_ptr<render::Backend> {
    return nullptr;
  };
  const auto ok = [] { return std::string(); };
  EXPECT_THROW(render::register_backend_factory("cpu", make, ok), std::invalid_argument);
  EXPECT_THROW(render::register_backend_factory("auto", make, ok), std::invalid_argument);
}

TEST(CudaRegistry, CudaWithoutUsableDeviceIsAConfigErrorWithTheReason) {
  const std::string why = gpu_missing();
  if (why.empty()) GTEST_SKIP() << "a usable GPU is present: 'cuda' is expected to work here";
  render::BackendConfig c;
  c.kind = "cuda";
  try {
    make_backend(c);
    FAIL() << "cuda must be refused without a usable device";
  } catch (const core::ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'cuda'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("device"), std::string::npos) << msg;
    if (list_devices().empty()) {
      const std::string runtime = no_device_reason();
      ASSERT_FALSE(runtime.empty());
      EXPECT_NE(msg.find(runtime), std::string::npos)
          << "the message should carry the CUDA runtime's reason '" << runtime << "': " << msg;
    }
  }
}

TEST(CudaRegistry, AutoFallsBackToCpuWithoutDeviceAndPicksCudaWithOne) {
  render::BackendConfig c;
  c.kind = "auto";
  const auto b = make_backend(c);
  EXPECT_EQ(b->name(), gpu_missing().empty() ? "cuda" : "cpu");
  c.kind = "cpu";
  EXPECT_EQ(make_backend(c)->name(), "cpu");
  c.kind = "opencl";
  EXPECT_THROW(make_backend(c), core::ConfigError);
}

}  // namespace
}  // namespace rmgs::cuda::test
