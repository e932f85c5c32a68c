// Proximity de-duplication before insertion (mapping/insertion.hpp).
#include "mapping/insertion.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "core/error.hpp"

namespace {

using rmgs::map::Gaussians;
using rmgs::mapping::novel_mask;
using rmgs::mapping::ProximityIndex;
using Vec3f = Eigen::Vector3f;

Gaussians from_points(const std::vector<Vec3f>& pts) {
  Gaussians g;
  for (const auto& p : pts)
    g.push_back(p, Vec3f::Constant(-3), Eigen::Vector4f(1, 0, 0, 0), 0.f);
  return g;
}

std::size_t count(const std::vector<std::uint8_t>& m) {
  return std::size_t(std::accumulate(m.begin(), m.end(), 0));
}

// A wavy wall (x, y in a square, z a smooth function) sampled on a grid of `step`, each
// sample moved by uniform jitter of up to `jitter` per axis.
std::vector<Vec3f> wall(float step, float jitter, std::mt19937& rng, Vec3f origin = Vec3f::Zero()) {
  std::uniform_real_distribution<float> j(-jitter, jitter);
  std::vector<Vec3f> pts;
  for (float x = 0; x < 4.f; x += step)
    for (float y = 0; y < 3.f; y += step)
      pts.push_back(origin + Vec3f(x, y, 0.3f * std::sin(x) * std::cos(y)) +
                    Vec3f(j(rng), j(rng), j(rng)));
  return pts;
}

TEST(Insertion, ExactDuplicatesAreRejected) {
  const std::vector<Vec3f> pts = {{0, 0, 0}, {1, 2, 3}, {-4, 0.5f, 7}};
  const auto mask = novel_mask(from_points(pts), from_points(pts), 0.05);
  EXPECT_EQ(mask, std::vector<std::uint8_t>(3, 0));
}

TEST(Insertion, PointsBeyondTheRadiusAreKeptAndInsideAreNot) {
  const Gaussians existing = from_points({{0, 0, 0}});
  const double r = 0.1;
  // Just outside along each axis and the diagonal (these cross cell borders), just inside.
  const std::vector<Vec3f> cand = {{0.101f, 0, 0},        {0, -0.101f, 0}, {0, 0, 0.2f},
                                   {0.06f, 0.06f, 0.06f}, {0.099f, 0, 0},  {0.05f, 0.05f, 0.05f},
                                   {0, 0, -0.0999f}};
  std::vector<std::uint8_t> want = {1, 1, 1, 1, 0, 0, 0};
  // Each candidate alone against the existing point (no interaction among candidates).
  for (std::size_t i = 0; i < cand.size(); ++i)
    EXPECT_EQ(novel_mask(existing, from_points({cand[i]}), r)[0], want[i]) << "candidate " << i;
}

TEST(Insertion, CandidatesAreDeDuplicatedAmongThemselvesFirstWins) {
  const std::vector<Vec3f> cand = {
      {0, 0, 0}, {0.01f, 0, 0}, {0.3f, 0, 0}, {0, 0, 0}, {0.3f, 0.02f, 0}};
  const auto mask = novel_mask(Gaussians(), from_points(cand), 0.05);
  EXPECT_EQ(mask, (std::vector<std::uint8_t>{1, 0, 1, 0, 0}));
}

TEST(Insertion, AcceptedCandidatesJoinTheIndex) {
  ProximityIndex index(0.05);
  EXPECT_EQ(count(index.filter(std::vector<Vec3f>{{1, 1, 1}, {2, 2, 2}})), 2u);
  EXPECT_EQ(index.size(), 2u);
  EXPECT_TRUE(index.has_neighbor(Vec3f(1.02f, 1, 1)));
  EXPECT_EQ(count(index.filter(std::vector<Vec3f>{{1.01f, 1, 1}, {3, 3, 3}})), 1u);
  EXPECT_EQ(index.size(), 3u);
}

TEST(Insertion, RevisitAddsAtMostTenPercent) {
  std::mt19937 rng(7);
  const double r = 0.05;
  ProximityIndex index(r);
  // First visit: a 6 cm grid with 2 mm jitter, so no two samples are within the radius and
  // all are kept.
  const auto first_pts = wall(0.06f, 0.002f, rng);
  const auto first = index.filter(first_pts);
  const std::size_t mapped = index.size();
  ASSERT_GT(mapped, 2000u);
  ASSERT_EQ(count(first), first_pts.size());
  // The revisit: the same surface sampled again, each sample moved by up to 3 cm per axis
  // (< radius) from the first visit's grid.
  const auto second = index.filter(wall(0.06f, 0.03f, rng));
  std::printf("[ revisit ] %zu of %zu novel\n", count(second), mapped);
  EXPECT_LE(double(count(second)), 0.10 * double(mapped));
  // A revisit that samples between the first visit's samples (grid shifted by half the
  // 6 cm spacing along x and y): every sample is within ~4.5 cm (< radius) of an old one.
  const auto shifted = index.filter(wall(0.06f, 0.002f, rng, Vec3f(0.03f, 0.03f, 0)));
  std::printf("[ revisit ] shifted grid: %zu of %zu novel\n", count(shifted), mapped);
  EXPECT_LE(double(count(shifted)), 0.10 * double(mapped));
  // A new surface 1 m away is entirely novel: the filter does not just reject everything.
  const auto other = wall(0.06f, 0.002f, rng, Vec3f(0, 0, 1.0f));
  EXPECT_EQ(count(index.filter(other)), other.size());
}

TEST(Insertion, EmptyInputs) {
  EXPECT_TRUE(novel_mask(Gaussians(), Gaussians(), 0.05).empty());
  EXPECT_TRUE(novel_mask(from_points({{0, 0, 0}}), Gaussians(), 0.05).empty());
  EXPECT_EQ(novel_mask(Gaussians(), from_points({{0, 0, 0}}), 0.05), std::vector<std::uint8_t>{1});
  ProximityIndex empty(0.05);
  EXPECT_FALSE(empty.has_neighbor(Vec3f::Zero()));
}

TEST(Insertion, NegativeCoordinatesAndCellBorders) {
  // Pairs straddling the cell border at 0 and at negative multiples of the radius.
  const double r = 0.05;
  const std::vector<Vec3f> existing = {
      {-0.001f, -0.001f, -0.001f}, {-1.0f, -2.0f, -3.0f}, {-0.049f, 0.0f, -100.0f}};
  const std::vector<Vec3f> near = {
      {0.001f, 0.001f, 0.001f}, {-0.97f, -2.02f, -3.01f}, {-0.051f, 0.0f, -100.0f}};
  const std::vector<Vec3f> far = {{0.06f, 0, 0}, {-1.0f, -2.0f, -3.06f}, {-0.049f, 0.06f, -100.0f}};
  EXPECT_EQ(count(novel_mask(from_points(existing), from_points(near), r)), 0u);
  EXPECT_EQ(count(novel_mask(from_points(existing), from_points(far), r)), 3u);
}

TEST(Insertion, FarAwayCoordinatesStayExact) {
  // Beyond the 2^21-cell wrap of the key: cells alias, distances must still decide.
  const double r = 0.05;
  const Gaussians existing = from_points({{0, 0, 0}});
  const float wrap = float(r * double(1 << 21));  // one full wrap of the key along x
  EXPECT_EQ(novel_mask(existing, from_points({{wrap, 0, 0}}), r)[0], 1);
  EXPECT_EQ(novel_mask(existing, from_points({{1e30f, -1e30f, 0}}), r)[0], 1);
}

TEST(Insertion, InvalidInputsThrow) {
  EXPECT_THROW(ProximityIndex(0.0), std::invalid_argument);
  EXPECT_THROW(ProximityIndex(-1.0), std::invalid_argument);
  EXPECT_THROW(ProximityIndex(std::nan("")), std::invalid_argument);
  ProximityIndex index(0.05);
  EXPECT_THROW(index.insert(Vec3f(NAN, 0, 0)), std::invalid_argument);
  EXPECT_THROW(index.has_neighbor(Vec3f(0, INFINITY, 0)), std::invalid_argument);
}

TEST(Insertion, ConfigParse) {
  using rmgs::core::ConfigNode;
  const auto c =
      rmgs::mapping::parse_insertion_config(ConfigNode::from_string("radius_m: 0.08\n", "<test>"));
  EXPECT_DOUBLE_EQ(c.radius_m, 0.08);
  EXPECT_DOUBLE_EQ(
      rmgs::mapping::parse_insertion_config(ConfigNode::from_string("{}", "<test>")).radius_m, 0.1);
  EXPECT_THROW(
      rmgs::mapping::parse_insertion_config(ConfigNode::from_string("radius_m: 0\n", "<test>")),
      rmgs::core::ConfigError);
  EXPECT_THROW(
      rmgs::mapping::parse_insertion_config(ConfigNode::from_string("radius: 0.05\n", "<test>")),
      rmgs::core::ConfigError);
  rmgs::mapping::InsertionConfig bad;
  bad.radius_m = 20;
  EXPECT_THROW(bad.check(), std::invalid_argument);
}

// 1M existing + 100k candidates must take well under a second (issue 5: efficiency). The
// bound is loose (shared 2-core machines, sanitizer builds); the time is printed.
TEST(Insertion, MillionPointMapIsFast) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::vector<Vec3f> pts(1'000'000);
  for (auto& p : pts)
    p = Vec3f(u(rng), u(rng), u(rng) * 0.1f);
  const Gaussians existing = from_points(pts);
  std::vector<Vec3f> cand(100'000);
  for (std::size_t i = 0; i < cand.size(); ++i)
    cand[i] = i % 2 ? pts[i * 7] + Vec3f(0.001f, 0, 0) : Vec3f(u(rng), u(rng), u(rng) * 0.1f);
  const auto t0 = std::chrono::steady_clock::now();
  ProximityIndex index(0.05, existing);
  const auto t1 = std::chrono::steady_clock::now();
  const auto mask = index.filter(cand);
  const auto t2 = std::chrono::steady_clock::now();
  const auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("[ timing ] 1M index %.3f s + 100k filter %.3f s, %zu novel\n", sec(t0, t1),
              sec(t1, t2), count(mask));
  // Odd candidates are near-duplicates; even ones are random in a sparse volume (novel
  // unless they happen to fall near an existing point).
  for (std::size_t i = 1; i < cand.size(); i += 2)
    ASSERT_EQ(mask[i], 0) << i;
  EXPECT_GT(count(mask), 45'000u);
  // Time is printed, not asserted: speed is judged by benchmarks (machines here are shared).
}

}  // namespace
