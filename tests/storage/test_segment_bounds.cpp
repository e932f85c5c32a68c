// Segment bounding boxes (segment_bounds.hpp): the sky shell is left out, the box of the
// surface Gaussians is exact, scattered clusters fall back to the plain box, and the map's
// bounds in MapInfo are the union of its segments' boxes.
#include <gtest/gtest.h>

#include <cmath>

#include "map_store_test_util.hpp"
#include "storage/segment_bounds.hpp"

using namespace rmgs;
using namespace rmgs::storage;
using namespace rmgs_store_test;

namespace {

void add(map::Gaussians* g, float x, float y, float z) {
  g->push_back({x, y, z}, {0, 0, 0}, {1, 0, 0, 0}, 0.f, {});
}

TEST(SegmentBounds, EmptyHasNone) {
  EXPECT_FALSE(segment_bounds(map::Gaussians(0)).has_value());
}

TEST(SegmentBounds, SkyShellIsLeftOut) {
  map::Gaussians g(0);
  for (int i = 0; i < 80; ++i)  // a 10 m × 4 m × 2 m room
    add(&g, float(i % 10), float((i / 10) % 4), float(i % 3));
  for (int i = 0; i < 20; ++i) {  // a fifth of the Gaussians on a 500 m shell
    const double a = i * 0.3;
    add(&g, float(500 * std::cos(a)), float(500 * std::sin(a)), 50.f);
  }
  const auto b = segment_bounds(g);
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->min.x(), 0);
  EXPECT_DOUBLE_EQ(b->max.x(), 9);
  EXPECT_DOUBLE_EQ(b->max.y(), 3);
  EXPECT_DOUBLE_EQ(b->max.z(), 2);
}

TEST(SegmentBounds, ScatteredClustersGiveThePlainBox) {
  map::Gaussians g(0);
  add(&g, -400, 0, 0);
  add(&g, 400, 0, 0);
  add(&g, 0, 400, 0);
  add(&g, 0, -400, 0);  // the median (0, 0, 0) is 400 m from every mean
  const auto b = segment_bounds(g);
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->min.x(), -400);
  EXPECT_DOUBLE_EQ(b->max.y(), 400);
}

TEST(SegmentBounds, MergeTakesBoth) {
  const std::optional<Box> a = Box{{0, 0, 0}, {1, 1, 1}}, b = Box{{-1, 2, 0}, {0, 3, 4}};
  const auto m = merge(a, b);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->min, core::Vec3(-1, 0, 0));
  EXPECT_EQ(m->max, core::Vec3(1, 3, 4));
  EXPECT_EQ(merge(std::nullopt, b)->min, b->min);
  EXPECT_FALSE(merge(std::nullopt, std::nullopt).has_value());
}

using SegmentBoundsStore = TempDirTest;

TEST_F(SegmentBoundsStore, MapInfoIsTheUnionOfItsSegments) {
  MapStore s(db_path());
  const std::string map = s.create_map("m");
  EXPECT_FALSE(s.map_info(map).bounds.has_value());
  const std::string ses = s.create_session(map);
  CheckpointData d;
  d.segments.push_back(make_segment(0, 1, 40, 1));
  d.segments.push_back(make_segment(1, 1, 40, 2));
  s.checkpoint(ses, d);
  std::optional<Box> want;
  for (const SegmentRecord& r : d.segments)
    want = merge(want, segment_bounds(r.gaussians));
  const MapInfo info = s.map_info(map);
  ASSERT_TRUE(info.bounds.has_value());
  EXPECT_TRUE(info.bounds->min.isApprox(want->min));
  EXPECT_TRUE(info.bounds->max.isApprox(want->max));
  EXPECT_TRUE(s.list_maps().front().bounds.has_value());
}

}  // namespace
