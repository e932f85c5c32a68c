#include "loop/loop_candidates.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using rmgs::core::kNsPerSecond;
using rmgs::core::TimeNs;
using rmgs::core::Vec3;
using rmgs::loop::CandidateQuery;
using rmgs::loop::LoopCandidate;
using rmgs::loop::LoopCandidates;
using rmgs::loop::Loopframe;

const TimeNs kT0 = 1'700'000'000 * kNsPerSecond;

Loopframe live(std::uint64_t id, std::uint64_t index, double t_s, const Vec3& p) {
  return Loopframe{id, index, kT0 + rmgs::core::from_seconds(t_s), p, false};
}

std::vector<std::uint64_t> ids(const std::vector<LoopCandidate>& c) {
  std::vector<std::uint64_t> out;
  for (const auto& x : c)
    out.push_back(x.id);
  return out;
}

CandidateQuery open_query(double radius) {
  CandidateQuery q;
  q.radius_m = radius;
  q.skip_recent_count = 0;
  q.min_time_gap_s = 0.0;
  return q;
}

TEST(LoopCandidates, RadiusAndOrdering) {
  LoopCandidates c;
  // Ids are keyframe ids (not the indices); distances from the origin 3, 1, 2, 5, 2.
  c.add(live(10, 0, 0, Vec3(3, 0, 0)));
  c.add(live(20, 1, 10, Vec3(0, 1, 0)));
  c.add(live(30, 2, 20, Vec3(0, 0, -2)));
  c.add(live(40, 3, 30, Vec3(4, 3, 0)));
  c.add(live(50, 4, 40, Vec3(0, 2, 0)));
  const Loopframe current = live(60, 5, 100, Vec3::Zero());
  const auto found = c.query(current, open_query(3.0));
  EXPECT_EQ(ids(found), (std::vector<std::uint64_t>{20, 30, 50, 10}));  // 3.0 inclusive
  ASSERT_EQ(found.size(), 4u);
  EXPECT_DOUBLE_EQ(found[0].distance_m, 1.0);
  EXPECT_DOUBLE_EQ(found[3].distance_m, 3.0);
  EXPECT_FALSE(found[0].stored);
  EXPECT_EQ(ids(c.query(current, open_query(2.5))), (std::vector<std::uint64_t>{20, 30, 50}));
  EXPECT_TRUE(c.query(current, open_query(0.5)).empty());
  auto limited = open_query(100.0);
  limited.max_candidates = 2;
  EXPECT_EQ(ids(c.query(current, limited)), (std::vector<std::uint64_t>{20, 30}));
}

TEST(LoopCandidates, SkipsRecentIndicesAndShortTimeGaps) {
  LoopCandidates c;
  for (std::uint64_t i = 0; i < 10; ++i)
    c.add(live(100 + i, i, 10.0 * i, Vec3(0.1 * i, 0, 0)));
  // The current loopframe is the last one added: excluded itself.
  CandidateQuery q = open_query(50.0);
  q.skip_recent_count = 3;  // indices 6, 7, 8 skipped (and 9 is the current one)
  EXPECT_EQ(ids(c.query(109, q)), (std::vector<std::uint64_t>{105, 104, 103, 102, 101, 100}));
  q.skip_recent_count = 0;
  q.min_time_gap_s = 25.0;  // the current stamp is 90 s: 60 s and older pass, 70, 80 do not
  EXPECT_EQ(ids(c.query(109, q)), (std::vector<std::uint64_t>{106, 105, 104, 103, 102, 101, 100}));
  q.min_time_gap_s = 30.0;  // exactly 30 s apart: kept (a gap of at least 30 s)
  EXPECT_EQ(ids(c.query(109, q)).front(), 106u);
  q.skip_recent_count = 8;  // everything but index 0 skipped
  q.min_time_gap_s = 0.0;
  EXPECT_EQ(ids(c.query(109, q)), (std::vector<std::uint64_t>{100}));
  // A current loopframe that was not added (the next one), both rules together.
  q.skip_recent_count = 2;
  q.min_time_gap_s = 45.0;
  const Loopframe next = live(110, 10, 100, Vec3(0.5, 0, 0));
  // Index rule drops 8, 9; time rule (>= 45 s before t = 100) drops 6, 7, 8, 9.
  EXPECT_EQ(ids(c.query(next, q)), (std::vector<std::uint64_t>{105, 104, 103, 102, 101, 100}));
}

TEST(LoopCandidates, StoredLoopframesAreNeverExcludedByTimeOrIndex) {
  LoopCandidates c;
  // A stored map from an earlier session: indices and stamps of that session, which may
  // even collide with this session's.
  c.add(Loopframe{7, 9, kT0 + 95 * kNsPerSecond, Vec3(1, 0, 0), true});
  c.add(Loopframe{3, 2, kT0, Vec3(2, 0, 0), true});
  c.add(live(100, 0, 0, Vec3(0.5, 0, 0)));
  c.add(live(101, 9, 90, Vec3(0.2, 0, 0)));
  CandidateQuery q;
  q.radius_m = 10.0;
  q.skip_recent_count = 5;
  q.min_time_gap_s = 30.0;
  const Loopframe current = live(102, 10, 100, Vec3::Zero());
  const auto found = c.query(current, q);
  // 101 is recent (index and time); 100 passes both; 7 and 3 are stored.
  EXPECT_EQ(ids(found), (std::vector<std::uint64_t>{100, 7, 3}));
  EXPECT_FALSE(found[0].stored);
  EXPECT_TRUE(found[1].stored);
  EXPECT_TRUE(found[2].stored);
}

TEST(LoopCandidates, PositionUpdatesRebuildTheTree) {
  LoopCandidates c;
  c.add(live(1, 0, 0, Vec3(10, 0, 0)));
  c.add(live(2, 1, 100, Vec3(20, 0, 0)));
  const Loopframe current = live(3, 10, 1000, Vec3::Zero());
  EXPECT_TRUE(c.query(current, open_query(5.0)).empty());
  c.update_position(2, Vec3(0, 4, 0));  // a pose-graph correction moved it
  EXPECT_EQ(ids(c.query(current, open_query(5.0))), (std::vector<std::uint64_t>{2}));
  c.update_positions({{1, Vec3(0, 0, 1)}, {2, Vec3(30, 0, 0)}});
  EXPECT_EQ(ids(c.query(current, open_query(5.0))), (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(c.get(1).position_world, Vec3(0, 0, 1));
  // A failed batch changes nothing.
  EXPECT_THROW(c.update_positions({{1, Vec3(5, 5, 5)}, {99, Vec3::Zero()}}), std::invalid_argument);
  EXPECT_EQ(c.get(1).position_world, Vec3(0, 0, 1));
  // Adding after a query is seen by the next one.
  c.add(live(4, 2, 200, Vec3(0, 0, -0.5)));
  EXPECT_EQ(ids(c.query(current, open_query(5.0))), (std::vector<std::uint64_t>{4, 1}));
}

TEST(LoopCandidates, MatchesBruteForceOnRandomTrajectory) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  LoopCandidates c;
  std::vector<Loopframe> all;
  for (std::uint64_t i = 0; i < 500; ++i) {
    all.push_back(live(1000 + 3 * i, i, 2.0 * i, Vec3(u(rng), u(rng), 0.1 * u(rng))));
    c.add(all.back());
  }
  CandidateQuery q;
  q.radius_m = 12.0;
  q.skip_recent_count = 4;
  q.min_time_gap_s = 20.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Loopframe& current = all[std::size_t(rng() % all.size())];
    std::vector<std::pair<double, std::uint64_t>> expected;
    for (const auto& l : all) {
      const double d = (l.position_world - current.position_world).norm();
      const auto di = l.index > current.index ? l.index - current.index : current.index - l.index;
      const double dt = std::abs(double(l.stamp - current.stamp)) * 1e-9;
      if (l.id != current.id && d <= q.radius_m && di > q.skip_recent_count &&
          dt >= q.min_time_gap_s)
        expected.emplace_back(d, l.id);
    }
    std::sort(expected.begin(), expected.end());
    const auto found = c.query(current.id, q);
    ASSERT_EQ(found.size(), expected.size());
    for (std::size_t k = 0; k < found.size(); ++k)
      EXPECT_EQ(found[k].id, expected[k].second);
  }
}

TEST(LoopCandidates, EmptyAndBadInput) {
  LoopCandidates c;
  EXPECT_TRUE(c.query(live(1, 0, 0, Vec3::Zero()), CandidateQuery{}).empty());
  c.add(live(1, 5, 0, Vec3::Zero()));
  EXPECT_THROW(c.add(live(1, 6, 1, Vec3::Zero())), std::invalid_argument);  // duplicate id
  EXPECT_THROW(c.add(live(2, 5, 1, Vec3::Zero())), std::invalid_argument);  // index not after
  EXPECT_THROW(c.add(live(3, 7, 1, Vec3(NAN, 0, 0))), std::invalid_argument);
  EXPECT_NO_THROW(c.add(Loopframe{4, 0, 0, Vec3::Zero(), true}));  // stored: any order
  EXPECT_THROW(c.get(42), std::invalid_argument);
  EXPECT_THROW(c.update_position(42, Vec3::Zero()), std::invalid_argument);
  EXPECT_THROW(c.update_position(1, Vec3(0, INFINITY, 0)), std::invalid_argument);
  EXPECT_THROW(c.query(42, CandidateQuery{}), std::invalid_argument);
  CandidateQuery bad;
  bad.radius_m = 0.0;
  EXPECT_THROW(c.query(1, bad), std::invalid_argument);
  bad = CandidateQuery{};
  bad.min_time_gap_s = -1.0;
  EXPECT_THROW(c.query(1, bad), std::invalid_argument);
  EXPECT_EQ(c.size(), 2u);
  EXPECT_TRUE(c.contains(4));
}

}  // namespace
