// What a session extending a stored map starts from: map_seed_from_store groups the stored
// Gaussians and keyframes per segment and continues the ids; move_to_world re-expresses a
// frame in the stored map's frame (pose, points, covariances).
#include <gtest/gtest.h>

#include <cmath>

#include "../storage/map_store_test_util.hpp"
#include "service/frame_conversion.hpp"
#include "service/map_seed.hpp"

namespace {

using namespace rmgs;
using namespace rmgs_store_test;

using MapSeedTest = TempDirTest;

TEST_F(MapSeedTest, StoredSegmentsBecomeSeedSegments) {
  storage::MapStore s(db_path());
  const std::string map = s.create_map("m");
  const std::string ses = s.create_session(map);
  storage::CheckpointData d;
  d.segments.push_back(make_segment(0, 1, 30, 1));
  d.segments.push_back(make_segment(1, 1, 20, 2));
  d.segments.back().intrinsics.reset();  // no camera: its keyframes cannot train
  for (std::uint64_t k = 0; k < 5; ++k)
    d.keyframes.push_back(make_keyframe(k, k < 3 ? 0 : 1));
  s.checkpoint(ses, d);

  const service::MapSeed seed = service::map_seed_from_store(s.load_map(map));
  ASSERT_EQ(seed.segments.size(), 2u);
  EXPECT_EQ(seed.next_segment_id, 2u);
  EXPECT_EQ(seed.next_keyframe_id, 5u);
  EXPECT_EQ(seed.segments[0].id, 0u);
  EXPECT_EQ(seed.segments[0].gaussians.size(), 30u);
  EXPECT_EQ(seed.segments[0].keyframes.size(), 3u);
  EXPECT_DOUBLE_EQ(seed.segments[0].intrinsics.fx, 300.5);
  EXPECT_EQ(seed.segments[1].gaussians.size(), 20u);
  EXPECT_TRUE(seed.segments[1].keyframes.empty());
  EXPECT_EQ(seed.gaussians(), 50u);
  EXPECT_EQ(seed.keyframes(), 3u);
  // The Gaussians are the stored ones, in order.
  const storage::SegmentRecord& r = d.segments[1];
  EXPECT_TRUE(seed.segments[1].gaussians.means[7].isApprox(r.gaussians.means[7]));
  EXPECT_FALSE(seed.T_map_first_imu.has_value());
}

TEST(MoveToWorld, MovesPosePointsAndCovariances) {
  mapping::MapperFrame f;
  f.T_world_imu = core::SE3(core::SO3(), core::Vec3(1, 0, 0));
  map::WorldPoint p;
  p.p = core::Vec3(2, 0, 0);
  p.cov = core::Vec3(0.04, 0.01, 0.01).asDiagonal();
  f.points.push_back(p);
  // 90° about z, then 5 m up.
  const core::SE3 T(core::SO3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, core::Vec3::UnitZ()))),
                    core::Vec3(0, 0, 5));
  service::move_to_world(T, &f);
  EXPECT_TRUE(f.T_world_imu.translation().isApprox(core::Vec3(0, 1, 5)));
  EXPECT_TRUE(f.points[0].p.isApprox(core::Vec3(0, 2, 5)));
  EXPECT_NEAR(f.points[0].cov(1, 1), 0.04, 1e-12);  // the long axis now along y
  EXPECT_NEAR(f.points[0].cov(0, 0), 0.01, 1e-12);

  mapping::MapperFrame g = f;
  service::move_to_world(core::SE3(), &g);  // identity: untouched
  EXPECT_TRUE(g.points[0].p.isApprox(f.points[0].p));
}

}  // namespace
