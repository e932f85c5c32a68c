#include "loop/target_set.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
using rmgs::loop::FrustumView;
using rmgs::loop::PinholeIntrinsics;
using rmgs::loop::SegmentFilter;
using rmgs::loop::target_set;
using rmgs::loop::TargetSetConfig;
using rmgs::map::Gaussians;
using rmgs::map::Keyframe;

const PinholeIntrinsics kK{500.0, 500.0, 320.0, 240.0};

Keyframe keyframe(std::uint64_t id, const SE3& T_world_camera) {
  Keyframe k;
  k.id = id;
  k.T_world_camera = T_world_camera;
  k.width = 640;
  k.height = 480;
  return k;
}

// A camera at `centre` looking along world +x (camera z = world x, camera x = world -y,
// camera y = world -z).
SE3 looking_along_x(const Vec3& centre) {
  rmgs::core::Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  return SE3(SO3::from_matrix(R), centre);
}

struct Scene {
  Gaussians g;
  std::vector<std::uint32_t> segment;
  void add(const Vec3& p, std::uint32_t seg) {
    g.push_back(p.cast<float>(), Eigen::Vector3f::Zero(), Eigen::Vector4f(1, 0, 0, 0), 0.f);
    segment.push_back(seg);
  }
};

// View A at the origin looking along +z; view B at (100, 0, 0) looking along +x.
Scene scene() {
  Scene s;
  s.add(Vec3(0, 0, 5), 1);        // 0: A, centre of the image
  s.add(Vec3(0, 0, -5), 1);       // 1: behind A
  s.add(Vec3(0, 0, 0.1), 1);      // 2: in front of A, closer than the near plane
  s.add(Vec3(10, 0, 5), 1);       // 3: right of A's image (u = 1320)
  s.add(Vec3(0, 0, 30), 1);       // 4: A, beyond d_max = 20
  s.add(Vec3(0, 0, 5), 2);        // 5: A, but in the excluded segment 2
  s.add(Vec3(-3.19, 2.3, 5), 1);  // 6: A, near the top-left corner (u = 1, v = 470)
  s.add(Vec3(3.21, 0, 5), 1);     // 7: just right of A's image (u = 641)
  s.add(Vec3(105, 1, 0.5), 3);    // 8: B only
  return s;
}

std::vector<Keyframe> views_a_b() {
  return {keyframe(0, SE3()), keyframe(1, looking_along_x(Vec3(100, 0, 0)))};
}

TEST(TargetSet, FrustumDistanceAndExclusion) {
  const Scene s = scene();
  const std::vector<Keyframe> kf = views_a_b();
  TargetSetConfig c;
  c.d_max_m = 20.0;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 6, 8}));
  EXPECT_EQ(target_set(s.g, s.segment, {kf[0]}, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 6}));
  EXPECT_EQ(target_set(s.g, s.segment, {kf[1]}, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{8}));
  // No exclusion: the other segment's copy is in; excluding segment 1 leaves 5 and 8.
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {}}, c),
            (std::vector<std::size_t>{0, 5, 6, 8}));
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {1, 2}}, c),
            (std::vector<std::size_t>{8}));
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {4, 1}}, c),
            (std::vector<std::size_t>{5, 8}));
  // Only some segments: segment 3 alone; 1 and 3 less 1.
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{3}, {}}, c),
            (std::vector<std::size_t>{8}));
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{1, 3}, {1}}, c),
            (std::vector<std::size_t>{8}));
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{1, 3}, {}}, c),
            (std::vector<std::size_t>{0, 6, 8}));
  // d_max: 31 m takes Gaussian 4 in; 4.9 m leaves only what is within 4.9 m of a camera.
  c.d_max_m = 31.0;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 4, 6, 8}));
  c.d_max_m = 5.5;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 8}));
  // The near plane: at 0.05 m Gaussian 2 (z = 0.1) is in.
  c = TargetSetConfig{};
  c.near_m = 0.05;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 2, 6, 8}));
  // A margin widens the image: 2 px takes Gaussian 7 (u = 641) in, 1001 px Gaussian 3 (u = 1320)
  // too; a negative one shrinks it past Gaussian 6 (u = 1).
  c = TargetSetConfig{};
  c.margin_px = 2.0;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 6, 7, 8}));
  c.margin_px = 1001.0;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 3, 6, 7, 8}));
  c.margin_px = -2.0;
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {2}}, c),
            (std::vector<std::size_t>{0, 8}));
}

TEST(TargetSet, DistanceIsFromTheSameView) {
  // A Gaussian inside A's frustum but 50 m from A, and 5 m from camera B that does not see
  // it: not a target.
  Scene s;
  s.add(Vec3(0, 0, 50), 0);
  const std::vector<Keyframe> kf = {keyframe(0, SE3()),
                                    keyframe(1, SE3(SO3::exp(Vec3(0, M_PI, 0)), Vec3(0, 0, 55)))};
  TargetSetConfig c;
  c.d_max_m = 10.0;
  EXPECT_TRUE(target_set(s.g, s.segment, {kf[0]}, kK, SegmentFilter{{}, {}}, c).empty());
  // B looks back along -z from z = 55, so it sees the Gaussian at 5 m.
  EXPECT_EQ(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {}}, c),
            (std::vector<std::size_t>{0}));
}

TEST(TargetSet, EmptyInputs) {
  const Scene s = scene();
  EXPECT_TRUE(target_set(s.g, s.segment, std::vector<Keyframe>{}, kK, {}).empty());
  EXPECT_TRUE(target_set(Gaussians(), {}, views_a_b(), kK, {}).empty());
  // Everything excluded.
  EXPECT_TRUE(target_set(s.g, s.segment, views_a_b(), kK, SegmentFilter{{}, {1, 2, 3}}).empty());
}

TEST(TargetSet, RejectsBadInput) {
  const Scene s = scene();
  const std::vector<Keyframe> kf = views_a_b();
  std::vector<std::uint32_t> short_ids(s.segment.begin(), s.segment.end() - 1);
  EXPECT_THROW(target_set(s.g, short_ids, kf, kK, {}), std::invalid_argument);
  EXPECT_THROW(target_set(s.g, s.segment, kf, PinholeIntrinsics{0, 500, 320, 240}, {}),
               std::invalid_argument);
  EXPECT_THROW(target_set(s.g, s.segment, kf, PinholeIntrinsics{500, 500, NAN, 240}, {}),
               std::invalid_argument);
  std::vector<Keyframe> bad = kf;
  bad[1].width = 0;
  try {
    target_set(s.g, s.segment, bad, kK, {});
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("view 1"), std::string::npos) << e.what();
  }
  TargetSetConfig c;
  c.d_max_m = 0.0;
  EXPECT_THROW(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {}}, c), std::invalid_argument);
  c = TargetSetConfig{};
  c.near_m = -1.0;
  EXPECT_THROW(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {}}, c), std::invalid_argument);
  c = TargetSetConfig{};
  c.margin_px = INFINITY;
  EXPECT_THROW(target_set(s.g, s.segment, kf, kK, SegmentFilter{{}, {}}, c), std::invalid_argument);
}

// Many Gaussians (the parallel path) against a direct serial evaluation.
TEST(TargetSet, MatchesSerialReferenceOnLargeMap) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-40.0, 40.0);
  Scene s;
  for (int i = 0; i < 300000; ++i)
    s.add(Vec3(u(rng), u(rng), 0.25 * u(rng)), std::uint32_t(i % 7));
  std::vector<FrustumView> views;
  for (int v = 0; v < 6; ++v) {
    const SE3 T = SE3(SO3::exp(Vec3(0.3 * v, 1.0 * v, 0.1)), Vec3(3.0 * v - 8, 2.0 - v, 0.5));
    views.push_back(FrustumView{T, 320 + 40 * v, 240, {300.0 + 10 * v, 310.0, 160.0, 120.0}});
  }
  TargetSetConfig c;
  c.d_max_m = 15.0;
  c.margin_px = 3.0;
  const std::vector<std::uint32_t> excluded = {3, 5};
  std::vector<std::size_t> expected;
  for (std::size_t i = 0; i < s.g.size(); ++i) {
    if (s.segment[i] == 3 || s.segment[i] == 5) continue;
    const Vec3 p = s.g.means[i].cast<double>();
    for (const FrustumView& v : views) {
      if ((p - v.T_world_camera.translation()).norm() > c.d_max_m) continue;
      const Vec3 q = v.T_world_camera.inverse() * p;
      if (q.z() <= c.near_m) continue;
      const double px = v.intrinsics.fx * q.x() / q.z() + v.intrinsics.cx;
      const double py = v.intrinsics.fy * q.y() / q.z() + v.intrinsics.cy;
      if (px >= -3 && px < v.width + 3 && py >= -3 && py < v.height + 3) {
        expected.push_back(i);
        break;
      }
    }
  }
  ASSERT_GT(expected.size(), 1000u);
  EXPECT_EQ(target_set(s.g, s.segment, views, SegmentFilter{{}, excluded}, c), expected);
}

TEST(SelectKeyframesAround, NearestFirstWithCountAndRadius) {
  std::vector<Keyframe> kf;
  // Ids 10..19 along x, 1 m apart, stored out of id order.
  for (int i : {3, 0, 9, 5, 1, 7, 2, 8, 4, 6})
    kf.push_back(keyframe(10 + i, SE3(SO3(), Vec3(i, 0, 0))));
  const auto ids_of = [&](const std::vector<std::size_t>& positions) {
    std::vector<std::uint64_t> ids;
    for (const std::size_t p : positions)
      ids.push_back(kf[p].id);
    return ids;
  };
  using rmgs::loop::KeyframeNeighbourhood;
  using rmgs::loop::select_keyframes_around;
  EXPECT_EQ(ids_of(select_keyframes_around(kf, 15, KeyframeNeighbourhood{3, 0.0})),
            (std::vector<std::uint64_t>{15, 14, 16}));
  EXPECT_EQ(ids_of(select_keyframes_around(kf, 15, KeyframeNeighbourhood{0, 2.5})),
            (std::vector<std::uint64_t>{15, 14, 16, 13, 17}));
  EXPECT_EQ(ids_of(select_keyframes_around(kf, 10, KeyframeNeighbourhood{4, 10.0})),
            (std::vector<std::uint64_t>{10, 11, 12, 13}));
  EXPECT_EQ(select_keyframes_around(kf, 19, KeyframeNeighbourhood{0, 0.0}).size(), 10u);
  EXPECT_EQ(ids_of(select_keyframes_around(kf, 19, KeyframeNeighbourhood{1, 0.5})),
            (std::vector<std::uint64_t>{19}));
  EXPECT_THROW(select_keyframes_around(kf, 99), std::invalid_argument);
}

}  // namespace
