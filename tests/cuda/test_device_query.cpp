#include <gtest/gtest.h>

#include "cuda/device_query.hpp"

TEST(CudaDeviceQuery, ListsDevicesOrSaysWhyNot) {
  const auto devices = rmgs::cuda::list_devices();
  if (devices.empty()) {
    const std::string why = rmgs::cuda::no_device_reason();
    EXPECT_FALSE(why.empty()) << "an empty device list must come with a reason";
    GTEST_SKIP() << "no GPU: " << why;
  }
  for (const auto& d : devices) {
    EXPECT_FALSE(d.name.empty());
    EXPECT_GT(d.memory_bytes, 0u);
    EXPECT_GE(d.compute_major, 5);
  }
}
