// The voxel map of planes: octree subdivision, incremental update and freezing, queries,
// sliding/eviction with memory counts, the key hash and the config section.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <unordered_set>
#include <vector>

#include "frontend/lidar/voxel_map.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using core::Mat3;
using core::Vec3;

namespace {

const Mat3 kCov = 1e-6 * Mat3::Identity();  // 1 mm points

// A grid of points on the floor z = z0 over [x0, x1) × [y0, y1), spacing s.
void add_floor(std::vector<VoxelPoint>* out, double x0, double x1, double y0, double y1, double z0,
               double s) {
  for (double x = x0 + 0.5 * s; x < x1; x += s)
    for (double y = y0 + 0.5 * s; y < y1; y += s)
      out->push_back({Vec3(x, y, z0), kCov});
}

}  // namespace

TEST(VoxelOctreeTest, CornerIsSplitAndBothPlanesAreFoundAtLayerOne) {
  // In voxel (0,0,0) = [0, 0.5)³: a floor at z = 0.05 and a wall at x = 0.45.
  std::vector<VoxelPoint> pts;
  add_floor(&pts, 0, 0.5, 0, 0.5, 0.05, 0.05);
  for (double y = 0.025; y < 0.5; y += 0.05)
    for (double z = 0.025; z < 0.5; z += 0.05)
      pts.push_back({Vec3(0.45, y, z), kCov});
  std::mt19937_64 rng(1);
  std::shuffle(pts.begin(), pts.end(), rng);
  VoxelMap map;
  map.update(pts);
  ASSERT_EQ(map.num_voxels(), 1u);
  const VoxelOctree* root = map.find({0, 0, 0});
  ASSERT_NE(root, nullptr);
  EXPECT_EQ(root->state(), VoxelOctree::State::kSplit);
  EXPECT_FALSE(root->has_plane());
  EXPECT_EQ(root->num_points(), 0u);  // handed to the children
  // Octants below z = 0.25 with x < 0.25 (children 0, 2) hold only floor; octants above with
  // x ≥ 0.25 (children 5, 7) only wall.
  for (int i : {0, 2}) {
    const VoxelOctree* c = root->child(i);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->layer(), 1);
    ASSERT_TRUE(c->has_plane()) << "child " << i;
    EXPECT_GT(std::abs(c->plane().normal.z()), 0.999);
    EXPECT_NEAR(c->plane().centre.z(), 0.05, 1e-9);
  }
  for (int i : {5, 7}) {
    const VoxelOctree* c = root->child(i);
    ASSERT_NE(c, nullptr);
    ASSERT_TRUE(c->has_plane()) << "child " << i;
    EXPECT_GT(std::abs(c->plane().normal.x()), 0.999);
    EXPECT_NEAR(c->plane().centre.x(), 0.45, 1e-9);
  }
  // The upper octants with x < 0.25 are empty.
  EXPECT_EQ(root->child(4), nullptr);
  EXPECT_EQ(root->child(6), nullptr);
  // Nothing deeper than max_layer.
  int deepest = 0;
  root->for_each_node([&](const VoxelOctree& n) { deepest = std::max(deepest, n.layer()); });
  EXPECT_LE(deepest, map.config().max_layer);
  // Queries on each plane find it.
  PlaneMatch m;
  ASSERT_TRUE(map.match(Vec3(0.1, 0.1, 0.051), kCov, &m));
  EXPECT_GT(std::abs(m.normal.z()), 0.999);
  EXPECT_EQ(m.layer, 1);
  ASSERT_TRUE(map.match(Vec3(0.449, 0.3, 0.4), kCov, &m));
  EXPECT_GT(std::abs(m.normal.x()), 0.999);
}

TEST(VoxelOctreeTest, RefitsEveryFewPointsAndFreezesAtMaxPoints) {
  VoxelMapConfig cfg;  // init 5, refit every 5, freeze at 50
  VoxelOctree node(Vec3(0.25, 0.25, 0.25), 0.25, 0);
  std::vector<VoxelPoint> pts;
  add_floor(&pts, 0, 0.5, 0, 0.5, 0.2, 0.0625);  // 64 points on one plane
  std::mt19937_64 rng(2);
  std::shuffle(pts.begin(), pts.end(), rng);
  for (int i = 0; i < 4; ++i)
    node.insert(pts[i], cfg);
  EXPECT_EQ(node.state(), VoxelOctree::State::kCollecting);
  EXPECT_FALSE(node.has_plane());
  node.insert(pts[4], cfg);  // 5th point: first fit
  ASSERT_TRUE(node.has_plane());
  EXPECT_EQ(node.plane().num_points, 5);
  for (int i = 5; i < 9; ++i)
    node.insert(pts[i], cfg);
  EXPECT_EQ(node.plane().num_points, 5);  // 4 new points: no refit yet
  node.insert(pts[9], cfg);
  EXPECT_EQ(node.plane().num_points, 10);
  for (int i = 10; i < 49; ++i)
    node.insert(pts[i], cfg);
  EXPECT_FALSE(node.frozen());
  EXPECT_EQ(node.num_points(), 49u);
  node.insert(pts[49], cfg);
  EXPECT_TRUE(node.frozen());
  EXPECT_EQ(node.num_points(), 0u);  // released
  EXPECT_EQ(node.plane().num_points, 50);
  const Plane before = node.plane();
  // Later points, even of another surface, change nothing.
  for (int i = 0; i < 20; ++i)
    node.insert({Vec3(0.1 + 0.01 * i, 0.3, 0.45 - 0.01 * i), kCov}, cfg);
  EXPECT_EQ(node.plane().num_points, 50);
  EXPECT_EQ(node.plane().normal, before.normal);
  EXPECT_EQ(node.plane().cov, before.cov);
  EXPECT_EQ(node.num_points(), 0u);
  VoxelMapStats s;
  node.add_stats(&s);
  EXPECT_EQ(s.frozen_nodes, 1u);
  EXPECT_EQ(s.planes, 1u);
  EXPECT_EQ(s.points, 0u);
}

TEST(VoxelMapTest, QueriesMatchOnFittedPlanesOnlyAndUseTheNeighbourNearAFace) {
  VoxelMap map;
  std::vector<VoxelPoint> pts;
  add_floor(&pts, -2, 2, -2, 2, 0.1, 0.05);  // 6400 points over 64 voxels (z key 0)
  map.update(pts);
  const VoxelMapStats s = map.stats();
  EXPECT_EQ(s.voxels, 64u);
  EXPECT_EQ(s.planes, 64u);
  EXPECT_EQ(s.frozen_nodes, 64u);  // 100 points per voxel ≥ 50
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.95, 1.95);
  std::normal_distribution<double> g(0.0, 0.002);
  const Mat3 cov_p = 1e-4 * Mat3::Identity();
  PlaneMatch m;
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(U(rng), U(rng), 0.1 + g(rng));
    ASSERT_TRUE(map.match(p, cov_p, &m)) << p.transpose();
    EXPECT_LT(std::abs(m.residual), 0.01);
    EXPECT_GT(std::abs(m.normal.z()), 0.999);
    EXPECT_NEAR(m.residual, m.normal.dot(p) + m.d, 1e-12);
    EXPECT_GT(m.sigma_l, m.sigma_plane);
  }
  // 1 m above, and 0.3 m above in the same voxel: no match.
  EXPECT_FALSE(map.match(Vec3(0.3, 0.3, 1.1), cov_p, &m));
  EXPECT_FALSE(map.match(Vec3(0.3, 0.3, 0.4), cov_p, &m));
  // Just below the floor's voxel (z key −1, absent; 0.24 m above its centre), within 3σ
  // (σ = 4.5 cm): found through the neighbour above.
  ASSERT_TRUE(map.match(Vec3(0.3, 0.3, -0.01), 2e-3 * Mat3::Identity(), &m));
  EXPECT_NEAR(m.residual * m.normal.z(), -0.11, 1e-3);
  // In the middle half of the absent voxel no neighbour is searched, however wide the gate.
  EXPECT_FALSE(map.match(Vec3(0.3, 0.3, -0.3), 1e-1 * Mat3::Identity(), &m));
}

TEST(VoxelMapTest, SlidingEvictsFarVoxelsAndMemoryGoesDown) {
  VoxelMapConfig cfg;
  cfg.half_map_size_m = 10.0;
  cfg.sliding_threshold_m = 1.0;
  VoxelMap map(cfg);
  std::vector<VoxelPoint> pts;
  add_floor(&pts, 0, 40, 0, 1, 0.1, 0.1);  // 80 × 2 voxels along x
  map.update(pts);
  const VoxelMapStats full = map.stats();
  EXPECT_EQ(full.voxels, 160u);
  EXPECT_GT(full.bytes, full.voxels * sizeof(VoxelOctree));
  // At x = 0: centres beyond x = 10 go (x keys 0..19 stay).
  EXPECT_EQ(map.slide(Vec3(0, 0, 0)), 120u);
  const VoxelMapStats near = map.stats();
  EXPECT_EQ(near.voxels, 40u);
  EXPECT_LT(near.bytes, full.bytes);
  EXPECT_LT(near.planes, full.planes);
  EXPECT_NE(map.find(map.key_of(Vec3(9.9, 0.5, 0.1))), nullptr);
  EXPECT_EQ(map.find(map.key_of(Vec3(10.1, 0.5, 0.1))), nullptr);
  // Moving less than the threshold does nothing; moving far drops everything here.
  EXPECT_EQ(map.slide(Vec3(0.5, 0, 0)), 0u);
  EXPECT_EQ(map.slide(Vec3(15, 0, 0)), 20u);  // keeps centres x in [5, 25]: keys 10..19
  EXPECT_EQ(map.num_voxels(), 20u);
  EXPECT_EQ(map.slide(Vec3(40, 0, 0)), 20u);
  EXPECT_EQ(map.num_voxels(), 0u);
  map.clear();
  EXPECT_EQ(map.stats().voxels, 0u);
  EXPECT_LT(map.stats().bytes, near.bytes);
}

TEST(VoxelMapTest, VoxelCapEvictsTheFarthestFirst) {
  VoxelMapConfig cfg;
  cfg.sliding_enabled = false;
  cfg.max_voxels = 100;
  VoxelMap map(cfg);
  map.slide(Vec3(0, 0, 0));  // records the position only
  std::vector<VoxelPoint> pts;
  add_floor(&pts, 0, 100, 0, 0.5, 0.1, 0.1);  // 200 voxels along x
  map.update(pts);
  EXPECT_LE(map.num_voxels(), 100u);
  EXPECT_GE(map.num_voxels(), 95u);
  // Survivors are the nearest to the origin.
  double farthest = 0;
  map.for_each_voxel([&](const VoxelKey& k, const VoxelOctree&) {
    farthest = std::max(farthest, map.centre_of(k).x());
  });
  EXPECT_LT(farthest, 50.5);
  EXPECT_NE(map.find(map.key_of(Vec3(0.2, 0.2, 0.1))), nullptr);
}

TEST(VoxelMapTest, KeysFloorNegativeCoordinatesAndHashSpreads) {
  VoxelMap map;
  const VoxelKey k = map.key_of(Vec3(-0.01, 0.49, 0.5));
  EXPECT_EQ(k.x, -1);
  EXPECT_EQ(k.y, 0);
  EXPECT_EQ(k.z, 1);
  EXPECT_LT((map.centre_of(k) - Vec3(-0.25, 0.25, 0.75)).norm(), 1e-12);
  // A dense 32³ block of keys: the low 16 bits behave like random (≈25.8k distinct expected).
  VoxelKeyHash h;
  std::unordered_set<std::size_t> low;
  for (int x = -16; x < 16; ++x)
    for (int y = -16; y < 16; ++y)
      for (int z = -16; z < 16; ++z)
        low.insert(h({x, y, z}) & 0xFFFF);
  EXPECT_GT(low.size(), 25000u);
}

TEST(VoxelMapTest, ParsesConfigSectionAndRejectsBadValues) {
  const auto ok = core::ConfigNode::from_string(
      "voxel_size_m: 1.0\nmax_layer: 3\nlayer_init_points: [5, 6, 7, 8]\nmax_points: 100\n"
      "min_eigen_value: 0.01\nmax_voxels: 5000\nsliding_enabled: false\n",
      "t");
  const VoxelMapConfig c = parse_voxel_map_config(ok);
  EXPECT_DOUBLE_EQ(c.voxel_size_m, 1.0);
  EXPECT_EQ(c.max_layer, 3);
  EXPECT_EQ(c.layer_init_points, (std::vector<int>{5, 6, 7, 8}));
  EXPECT_EQ(c.max_points, 100);
  EXPECT_DOUBLE_EQ(c.min_eigen_value, 0.01);
  EXPECT_EQ(c.max_voxels, 5000);
  EXPECT_FALSE(c.sliding_enabled);
  EXPECT_EQ(c.refit_every, 5);  // default kept
  const auto unknown = core::ConfigNode::from_string("voxel_size: 1.0\n", "t");
  EXPECT_THROW(parse_voxel_map_config(unknown), core::ConfigError);
  const auto range = core::ConfigNode::from_string("max_layer: 9\n", "t");
  EXPECT_THROW(parse_voxel_map_config(range), core::ConfigError);
  const auto init = core::ConfigNode::from_string("layer_init_points: [2]\n", "t");
  EXPECT_THROW(parse_voxel_map_config(init), core::ConfigError);
  VoxelMapConfig bad;
  bad.voxel_size_m = 0;
  EXPECT_THROW(VoxelMap{bad}, std::invalid_argument);
}
