// The real splat file from another 3DGS implementation, rendered by our rasterizer from
// viewpoints around its bounding box: the images must show a plausible object.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../render/test_rasterizer_scenes.hpp"
#include "gaussian_ply_test_util.hpp"
#include "render/backend.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs::storage {
namespace {

void write_ppm(const std::string& path, const render::RenderImages& img) {
  std::ofstream f(path, std::ios::binary);
  f << "P6\n" << img.width << " " << img.height << "\n255\n";
  for (float v : img.rgb)
    f.put(static_cast<char>(std::lround(255.f * std::clamp(v, 0.f, 1.f))));
}

TEST(DonutRender, RendersAPlausibleObjectFromAllAround) {
  if (!std::filesystem::exists(rmgs_ply_test::kDonut))
    GTEST_SKIP() << "missing " << rmgs_ply_test::kDonut;
  const map::Gaussians g = read_gaussian_ply(rmgs_ply_test::kDonut);
  const map::Bounds bounds = map::bounds_of(g);
  render::BackendConfig cfg;
  cfg.kind = "cpu";
  auto backend = render::make_backend(cfg);
  backend->add(g, 0);
  const std::string out_dir = std::string(RMGS_BINARY_DIR) + "/tests/donut_views";
  std::filesystem::create_directories(out_dir);
  for (int k = 0; k < 6; ++k) {
    const render::RenderImages img =
        backend->render(render::test::orbit_camera(bounds, k, 6, 160, 120));
    write_ppm(out_dir + "/view" + std::to_string(k) + ".ppm", img);
    std::size_t covered = 0;
    double sum = 0, sum2 = 0;
    for (std::size_t p = 0; p < img.alpha.size(); ++p) {
      if (img.alpha[p] < 0.5f) continue;
      ++covered;
      const double lum = (img.rgb[3 * p] + img.rgb[3 * p + 1] + img.rgb[3 * p + 2]) / 3.0;
      sum += lum;
      sum2 += lum * lum;
    }
    const double frac = double(covered) / img.alpha.size();
    EXPECT_GT(frac, 0.05) << "view " << k << ": the object covers part of the image";
    EXPECT_LT(frac, 0.95) << "view " << k << ": and not all of it";
    const std::size_t centre_px = (img.height / 2) * img.width + img.width / 2;
    const double mean = sum / std::max<std::size_t>(covered, 1);
    const double var = sum2 / std::max<std::size_t>(covered, 1) - mean * mean;
    EXPECT_GT(var, 1e-4) << "view " << k << ": textured, not flat";
    EXPECT_GT(mean, 0.05) << "view " << k;
    // The centre of a donut is its hole or its body; either way the depth there is sane.
    if (img.alpha[centre_px] > 0.5f) {
      EXPECT_NEAR(img.normalized_depth(centre_px), 2.2 * bounds.radius, 1.2 * bounds.radius);
    }
  }
}

}  // namespace
}  // namespace rmgs::storage
