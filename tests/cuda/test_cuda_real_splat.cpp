// The CUDA backend against the CPU backend on a REAL trained splat (../shared/data: the
// Mip-Splatting donut: the anisotropic, tiny and faint Gaussians that training leaves; SH
// degree 0), from viewpoints around it: images, and the gradients of every parameter type,
// each float backend also against the CPU rasterizer in double precision.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "cuda_test_util.hpp"
#include "render/cpu/rasterizer.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs::cuda::test {
namespace {

const std::string kDonut = std::string(RMGS_SHARED_DATA) + "/real/splat_ply/donut_3dgs.ply";

TEST(CudaRealSplat, DonutRendersAndDifferentiatesAsTheCpu) {
  RMGS_REQUIRE_GPU();
  if (!std::filesystem::exists(kDonut)) GTEST_SKIP() << "missing " << kDonut;
  const map::Gaussians g = storage::read_gaussian_ply(kDonut);
  ASSERT_GT(g.size(), 1000u);
  const map::Bounds bounds = map::bounds_of(g);
  auto gpu = make("cuda"), cpu = make("cpu");
  gpu->add(g, 0);
  cpu->add(g, 0);
  for (int k = 0; k < 3; ++k) {
    const std::string what = "view " + std::to_string(k);
    // Images at 160x120, as tests/storage renders the donut.
    const render::Camera big = render::test::orbit_camera(bounds, k, 3, 160, 120);
    const render::RenderImages a = gpu->render(big), b = cpu->render(big);
    EXPECT_LT(mean_abs_diff(a.rgb, b.rgb), 1e-4) << what;
    EXPECT_LT(mean_abs_diff(a.alpha, b.alpha), 1e-4) << what;
    double covered = 0;
    for (float al : b.alpha)
      covered += al > 0.5f;
    EXPECT_GT(covered / double(b.alpha.size()), 0.05) << what << ": the donut is in view";

    // Gradients at 64x48 (the emulated backward is slow): a random loss gradient on every
    // image, compared per parameter type.
    const render::Camera cam = render::test::orbit_camera(bounds, k, 3, 64, 48);
    const render::ImageGrads dL = random_image_grads(64, 48, 40 + k);
    render::GaussianGrads ga, gb;
    gpu->render_gradients(cam, dL, ga, nullptr);
    cpu->render_gradients(cam, dL, gb, nullptr);
    // The double-precision CPU rasterizer as the reference for both float backends.
    const map::GaussiansT<double> gd = g.cast<double>();
    render::ImageGradsT<double> dLd;
    dLd.rgb.assign(dL.rgb.begin(), dL.rgb.end());
    dLd.depth.assign(dL.depth.begin(), dL.depth.end());
    dLd.alpha.assign(dL.alpha.begin(), dL.alpha.end());
    render::cpu::ForwardState<double> st;
    render::cpu::forward(gd, cam, render::cpu::RasterOptions{}, &st);
    render::GaussianGradsT<double> gr;
    render::cpu::backward(gd, cam, render::cpu::RasterOptions{}, st, dLd, gr);
    render::GaussianGrads ref;
    ref.params = gr.params.cast<float>();
    for (const auto& m : gr.means2d)
      ref.means2d.push_back(m.cast<float>());
    // Near-duplicate Gaussians (training's clones) have depths within one float ulp: either
    // float backend may order such a pair unlike the double reference (a different last-bit
    // rounding of z), which moves both Gaussians' gradients. Measured on this donut: up to
    // 1.6e-3 relative, while random scenes agree within 1e-3 (test_cuda_rasterizer.cpp).
    // The bound allows that, and still catches any real error in a kernel (> 1e-2).
    constexpr double kBound = 5e-3;
    const auto check = [&](const char* name, const auto& cuda, const auto& cpu_f, const auto& dbl) {
      const double cc = rel_err(cuda, cpu_f), cd = rel_err(cuda, dbl), fd = rel_err(cpu_f, dbl);
      std::printf("%s %-10s cuda-cpu %.2e  cuda-double %.2e  cpu-double %.2e\n", what.c_str(), name,
                  cc, cd, fd);
      EXPECT_LT(cc, kBound) << what << " " << name << ": cuda vs cpu";
      EXPECT_LT(cd, kBound) << what << " " << name << ": cuda vs double";
    };
    check("means", ga.params.means, gb.params.means, ref.params.means);
    check("log_scales", ga.params.log_scales, gb.params.log_scales, ref.params.log_scales);
    check("rotations", ga.params.rotations, gb.params.rotations, ref.params.rotations);
    check("opacity", ga.params.opacity_logits, gb.params.opacity_logits, ref.params.opacity_logits);
    check("sh", ga.params.sh, gb.params.sh, ref.params.sh);
    check("means2d", ga.means2d, gb.means2d, ref.means2d);
  }
}

}  // namespace
}  // namespace rmgs::cuda::test
