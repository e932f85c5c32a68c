#include <gtest/gtest.h>

#include "map/gaussians.hpp"

using rmgs::map::Gaussians;

namespace {

Gaussians three(int degree) {
  Gaussians g(degree);
  for (int i = 0; i < 3; ++i) {
    std::vector<float> sh(g.sh_coeffs() * 3);
    for (std::size_t k = 0; k < sh.size(); ++k)
      sh[k] = 100.f * i + k;
    g.push_back({float(i), 0, 0}, {-1, -2, -3}, {1, 0, 0, 0}, 0.5f * i, sh);
  }
  return g;
}

}  // namespace

TEST(Gaussians, ShCoefficientCounts) {
  EXPECT_EQ(rmgs::map::sh_coeffs_for_degree(0), 1);
  EXPECT_EQ(rmgs::map::sh_coeffs_for_degree(3), 16);
  EXPECT_EQ(three(2).sh.size(), 3u * 9 * 3);
}

TEST(Gaussians, KeepIfCompactsEveryArrayInStep) {
  Gaussians g = three(1);
  g.keep_if({1, 0, 1});
  ASSERT_EQ(g.size(), 2u);
  g.check_consistent();
  EXPECT_EQ(g.means[1].x(), 2.f);
  EXPECT_EQ(g.opacity_logits[1], 1.0f);
  EXPECT_EQ(g.sh_of(1)[0], 200.f) << "SH of the third Gaussian moved to slot 1";
  EXPECT_EQ(g.sh_of(1)[11], 211.f);
  EXPECT_THROW(g.keep_if({1}), std::invalid_argument);
}

TEST(Gaussians, AppendCastAndValidation) {
  Gaussians a = three(3), b = three(3);
  a.append(b);
  EXPECT_EQ(a.size(), 6u);
  a.check_consistent();
  EXPECT_THROW(a.append(three(0)), std::invalid_argument);
  const auto d = a.cast<double>();
  EXPECT_EQ(d.size(), 6u);
  EXPECT_EQ(d.sh_of(5)[47], 247.0);
  a.sh.pop_back();
  EXPECT_THROW(a.check_consistent(), std::invalid_argument);
  Gaussians c(0);
  EXPECT_THROW(c.push_back({0, 0, 0}, {0, 0, 0}, {1, 0, 0, 0}, 0, {1, 2}), std::invalid_argument);
  c.resize(2);
  EXPECT_EQ(c.rotations[1], Eigen::Vector4f(1, 0, 0, 0));
  c.check_consistent();
}
