// The LoopCloser on a synthetic map: a revisit whose segment is the same scene drifted by a
// known transform is registered against the first visit, the loop is accepted, the pose
// graph moves the revisit's segment (and the world) most of the way back; a revisit of a
// repeated facade one bay over is rejected by the drift gate; a stored map's loopframe
// aligns a session placed metres off; with loop closure disabled nothing moves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <vector>

#include "loop/loop_closer.hpp"
#include "map/rigid_transform.hpp"

namespace {

using namespace rmgs;

// A disc-shaped Gaussian on a plane with normal n.
void add_disc(map::Gaussians* g, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const Eigen::Quaternionf q = Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), n);
  g->push_back(p, {-1.6f, -1.6f, -5.f}, {q.w(), q.x(), q.y(), q.z()}, 2.f, {});
}

// A courtyard corner: ground, two walls and a few boxes (every direction constrained).
map::Gaussians scene(float facade_shift = 0) {
  map::Gaussians g(0);
  for (float x = 0; x <= 20; x += 0.3f)
    for (float y = -8; y <= 8; y += 0.3f)
      add_disc(&g, {x, y, 0}, {0, 0, 1});
  for (float y = -8; y <= 8; y += 0.3f)
    for (float z = 0; z <= 6; z += 0.3f)
      add_disc(&g, {20, y, z}, {-1, 0, 0});
  for (float x = 0; x <= 20; x += 0.3f)
    for (float z = 0; z <= 6; z += 0.3f)
      add_disc(&g, {x, 8, z}, {0, -1, 0});
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(6, 17), uy(-6, 6);
  for (int b = 0; b < 6; ++b) {
    const Eigen::Vector3f c(ux(rng) + facade_shift, uy(rng), 0.5f);
    for (float a = -0.5f; a <= 0.5f; a += 0.2f)
      for (float h = 0; h <= 1.0f; h += 0.2f) {
        add_disc(&g, c + Eigen::Vector3f(-0.5f, a, h - 0.5f), {-1, 0, 0});
        add_disc(&g, c + Eigen::Vector3f(a, -0.5f, h - 0.5f), {0, -1, 0});
        add_disc(&g, c + Eigen::Vector3f(a, 0.5f, h - 0.5f), {0, 1, 0});
      }
  }
  return g;
}

map::Gaussians transformed(const map::Gaussians& g, const core::SE3& T) {
  map::Gaussians out = g;
  map::rigid_transform(out, T);
  return out;
}

// The IMU at `p`, its camera looking along +x (x right = −y, y down = −z).
core::SE3 imu_at(const core::Vec3& p) {
  return core::SE3(core::SO3(), p);
}
core::SE3 camera_of(const core::SE3& T_world_imu) {
  Eigen::Matrix3d R;
  R.col(0) = core::Vec3(0, -1, 0);
  R.col(1) = core::Vec3(0, 0, -1);
  R.col(2) = core::Vec3(1, 0, 0);
  return T_world_imu * core::SE3(core::SO3(Eigen::Quaterniond(R)), core::Vec3::Zero());
}

loop::LoopframeEvent event(std::uint32_t segment, double t_s, const core::SE3& T_world,
                           const core::SE3& T_odom) {
  loop::LoopframeEvent e;
  e.segment_id = segment;
  e.loopframe_id = 100 + segment;
  e.stamp = 1'700'000'000'000'000'000 + std::int64_t(t_s * 1e9);
  e.T_world_imu = T_world;
  e.T_odom_imu = T_odom;
  map::Keyframe k;
  k.id = e.loopframe_id;
  k.T_world_imu = T_world;
  k.T_world_camera = camera_of(T_world);
  k.width = 640;
  k.height = 480;
  k.is_loopframe = true;
  k.segment_id = segment;
  e.keyframes = {k};
  e.intrinsics = {300, 300, 320, 240};
  return e;
}

// A fake map: the Gaussians of each segment; corrections applied and recorded.
struct FakeMap {
  std::mutex m;
  std::map<std::uint32_t, map::Gaussians> segments;
  std::map<std::uint32_t, core::SE3> corrections;  // composed per segment
  core::SE3 world;
  loop::MapAccess access() {
    loop::MapAccess a;
    a.snapshot = [this] {
      std::lock_guard<std::mutex> lock(m);
      loop::MapAccess::Snapshot s;
      s.gaussians = map::Gaussians(0);
      for (const auto& [id, g] : segments) {
        s.gaussians.append(g);
        s.segment_ids.insert(s.segment_ids.end(), g.size(), id);
      }
      return s;
    };
    a.correct_segment = [this](std::uint32_t seg, const core::SE3& T) {
      std::lock_guard<std::mutex> lock(m);
      corrections[seg] = T * corrections[seg];
      segments[seg] = transformed(segments[seg], T);
    };
    a.correct_world = [this](const core::SE3& T) {
      std::lock_guard<std::mutex> lock(m);
      world = T * world;
    };
    return a;
  }
};

loop::LoopClosureConfig test_config() {
  loop::LoopClosureConfig c;
  c.in_session_loops = true;
  c.skip_recent = 3;
  c.min_time_gap_s = 20;
  return c;
}

// Nodes 0..4 around a square (only 0 sees the scene), node 5 back at node 0's place with
// the odometry drifted by D.
void run_revisit(loop::LoopCloser& closer, FakeMap& fake, const core::SE3& D,
                 const map::Gaussians& revisit_scene) {
  const core::Vec3 path[] = {
      {2, 0, 1.5}, {2, -30, 1.5}, {-28, -30, 1.5}, {-28, 0, 1.5}, {-12, 0, 1.5}};
  fake.segments[0] = scene();
  closer.start();
  for (std::uint32_t i = 0; i < 5; ++i)
    closer.post(event(i, 10.0 * i, imu_at(path[i]), imu_at(path[i])));
  const core::SE3 T5 = D * imu_at(path[0]);
  {
    std::lock_guard<std::mutex> lock(fake.m);
    fake.segments[5] = transformed(revisit_scene, D);
  }
  closer.post(event(5, 50.0, T5, T5));
  closer.drain();
}

TEST(LoopCloser, ADriftedRevisitIsClosed) {
  FakeMap fake;
  loop::LoopCloser closer(test_config(), fake.access());
  const core::SE3 D(core::SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.03, core::Vec3::UnitZ()))),
                    core::Vec3(0.3, -0.2, 0.05));
  run_revisit(closer, fake, D, scene());
  const loop::LoopClosureStats s = closer.stats();
  ASSERT_EQ(s.accepted, 1u) << "rejections: " << s.rejections.size();
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_EQ(s.loops[0].from, 100u);
  EXPECT_EQ(s.loops[0].to, 105u);
  // The loop moves node 5 (at D · p0) back to p0: by |D p0 − p0| (0.334 m), not |t_D|.
  const core::Vec3 p0(2, 0, 1.5);
  const double drift_m = (D * p0 - p0).norm();
  std::printf("  correction %.4f m, drift %.4f m\n", s.loops[0].correction_m, drift_m);
  EXPECT_NEAR(s.loops[0].correction_m, drift_m, 0.002);
  // Segment 5 moved most of the way back onto the first visit: the pose graph weighs the
  // loop against the odometry edges and leaves ~2.4 cm / 0.1° (bounded at 0.15 × the drift).
  ASSERT_TRUE(fake.corrections.count(5));
  const core::SE3 back = fake.corrections[5] * D;  // identity when fully corrected
  const double left_m = 0.15 * D.translation().norm();
  std::printf("  segment 5 left %.4f m %.4f deg, world %.4f m\n", back.translation().norm(),
              back.rotation().log().norm() * 180 / M_PI, (fake.world * D).translation().norm());
  EXPECT_LT(back.translation().norm(), left_m);
  EXPECT_LT(back.rotation().log().norm(), 0.15 * D.rotation().log().norm());
  EXPECT_LT((fake.world * D).translation().norm(), left_m);
  closer.stop();
  // The corrected session poses: node 5 near node 0 again.
  const auto nodes = closer.session_nodes();
  EXPECT_LT((nodes.at(5).T_world.translation() - p0).norm(), left_m);
}

TEST(LoopCloser, EveryRegistrationIsObservedWithItsInputs) {
  FakeMap fake;
  std::vector<loop::LoopTrial> trials;
  loop::MapAccess access = fake.access();
  access.observe_trial = [&](const loop::LoopTrial& t) { trials.push_back(t); };
  loop::LoopCloser closer(test_config(), std::move(access));
  const core::SE3 D(core::SO3(), core::Vec3(0.3, -0.2, 0.05));
  run_revisit(closer, fake, D, scene());
  closer.stop();
  ASSERT_EQ(trials.size(), 1u);
  const loop::LoopTrial& t = trials[0];
  EXPECT_EQ(t.from, 100u);
  EXPECT_EQ(t.to, 105u);
  EXPECT_EQ(t.to_stamp - t.from_stamp, 50'000'000'000);
  EXPECT_EQ((t.T_world_to.translation() - (D * imu_at({2, 0, 1.5})).translation()).norm(), 0.0);
  EXPECT_FALSE(t.coarse_first);
  EXPECT_GT(t.path_m, 0.0);
  // Before thinning: the whole revisit segment (all within 30 m of its keyframe) and more
  // of the first visit than the 0.2 m voxels keep.
  EXPECT_EQ(t.source.size(), scene().size());
  EXPECT_GT(t.target.size(), closer.stats().loops.at(0).target);
}

// The segment just before the revisit (4, far from the candidate in the graph) saw the place
// too, with the revisit's drift, and is in the candidate's frusta: the target is the
// candidate's graph neighbourhood only, so the loop measures the revisit against the first
// visit, not against the drifted copy (which would make the loop look like no drift at all).
TEST(LoopCloser, ADriftedCopyOutsideTheCandidatesNeighbourhoodIsNotTheTarget) {
  FakeMap fake;
  loop::LoopCloser closer(test_config(), fake.access());
  const core::SE3 D(core::SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, core::Vec3::UnitZ()))),
                    core::Vec3(0.3, -0.2, 0.0));
  fake.segments[4] = transformed(scene(), D);
  run_revisit(closer, fake, D, scene());
  const loop::LoopClosureStats s = closer.stats();
  ASSERT_EQ(s.accepted, 1u) << "rejections: " << s.rejections.size();
  // The revisit is at the first visit's place: T_from_to is the identity.
  const core::SE3& m = s.loops.at(0).T_from_to;
  // Measured 0.1 mm / 0.0006°; against the drifted copy it would be D (0.36 m / 1.1°).
  std::printf("  T_from_to %.4f m %.4f deg\n", m.translation().norm(),
              m.rotation().log().norm() * 180 / M_PI);
  EXPECT_LT(m.translation().norm(), 0.002);
  EXPECT_LT(m.rotation().log().norm(), 0.01 * M_PI / 180);
  closer.stop();
}

TEST(LoopCloser, ARepeatedFacadeOneBayOverIsRejected) {
  FakeMap fake;
  loop::LoopCloser closer(test_config(), fake.access());
  // The revisit sees boxes 4 m further on: the best fit moves it 4 m, more than drift.
  const map::Gaussians shifted = transformed(scene(), core::SE3(core::SO3(), {4, 0, 0}));
  run_revisit(closer, fake, core::SE3(), shifted);
  const loop::LoopClosureStats s = closer.stats();
  EXPECT_EQ(s.accepted, 0u);
  EXPECT_GE(s.candidates_tried, 1u);
  std::uint64_t rejected = 0;
  for (const auto& [why, n] : s.rejections)
    rejected += n;
  EXPECT_GE(rejected, 1u);
  EXPECT_TRUE(fake.corrections.empty());
}

TEST(LoopCloser, AStoredMapAlignsASessionPlacedOff) {
  FakeMap fake;
  fake.segments[0] = scene();
  loop::LoopCloser closer(test_config(), fake.access());
  closer.add_stored(event(0, 0.0, imu_at({2, 0, 1.5}), imu_at({2, 0, 1.5})));
  // The new session starts at the same place, but its initial pose is 1.2 m and 5° off.
  const core::SE3 off(core::SO3(Eigen::Quaterniond(Eigen::AngleAxisd(0.09, core::Vec3::UnitZ()))),
                      core::Vec3(1.0, -0.6, 0.0));
  {
    std::lock_guard<std::mutex> lock(fake.m);
    fake.segments[10] = transformed(scene(), off);
  }
  closer.start();
  const core::SE3 T = off * imu_at({2, 0, 1.5});
  closer.post(event(10, 1000.0, T, imu_at({0, 0, 0})));
  closer.drain();
  const loop::LoopClosureStats s = closer.stats();
  ASSERT_TRUE(s.aligned_to_stored);
  EXPECT_EQ(s.accepted, 1u);
  EXPECT_TRUE(s.loops.at(0).to_stored_map);
  // Measured 0.2 mm / 0.0006° left of the 1.17 m / 5.2° offset.
  const core::SE3 left = s.alignment * off;
  std::printf("  alignment left %.4f m %.4f deg\n", left.translation().norm(),
              left.rotation().log().norm() * 180 / M_PI);
  EXPECT_LT(left.translation().norm(), 0.002);
  EXPECT_LT(left.rotation().log().norm(), 0.01 * M_PI / 180);
  EXPECT_LT((fake.corrections[10] * off).translation().norm(), 0.002);
  EXPECT_LT((fake.corrections[10] * off).rotation().log().norm(), 0.01 * M_PI / 180);
}

TEST(LoopCloser, DisabledDoesNothing) {
  FakeMap fake;
  loop::LoopClosureConfig c = test_config();
  c.enabled = false;
  loop::LoopCloser closer(c, fake.access());
  run_revisit(closer, fake, core::SE3(core::SO3(), {0.3, 0, 0}), scene());
  EXPECT_EQ(closer.stats().events, 6u);
  EXPECT_EQ(closer.stats().candidates_tried, 0u);
  EXPECT_TRUE(fake.corrections.empty());
}

TEST(LoopCloser, InSessionLoopsOffLeaveARevisitAlone) {
  FakeMap fake;
  loop::LoopClosureConfig c = test_config();
  ASSERT_TRUE(loop::LoopClosureConfig{}.in_session_loops);  // on by default
  c.in_session_loops = false;
  loop::LoopCloser closer(c, fake.access());
  run_revisit(closer, fake, core::SE3(core::SO3(), {0.3, 0, 0}), scene());
  EXPECT_EQ(closer.stats().candidates_tried, 0u);
  EXPECT_TRUE(fake.corrections.empty());
}

TEST(LoopCloser, BadConfigAndMissingAccessAreRefused) {
  loop::LoopClosureConfig c;
  c.candidate_radius_m = -1;
  EXPECT_THROW(loop::LoopCloser(c, FakeMap().access()), std::invalid_argument);
  EXPECT_THROW(loop::LoopCloser(loop::LoopClosureConfig{}, loop::MapAccess{}),
               std::invalid_argument);
}

}  // namespace
