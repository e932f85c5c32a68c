#include "loop/pose_graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using rmgs::core::Mat6;
using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
using rmgs::core::Vec6;
using rmgs::loop::EdgeKind;
using rmgs::loop::PoseGraph;
using rmgs::loop::PoseGraphOptions;
using rmgs::loop::RobustLoss;

Mat6 information(double sigma_t, double sigma_r) {
  Vec6 d;
  d << Vec3::Constant(1.0 / (sigma_t * sigma_t)), Vec3::Constant(1.0 / (sigma_r * sigma_r));
  return d.asDiagonal();
}

SE3 yaw_pose(double x, double y, double yaw) {
  return SE3(SO3::exp(Vec3(0, 0, yaw)), Vec3(x, y, 0));
}

// n nodes (a multiple of 4) walking a square of side `side` metres, heading along each side.
std::vector<SE3> square(int n, double side) {
  std::vector<SE3> poses;
  const int per_side = n / 4;
  const double step = side / per_side;
  Vec3 p = Vec3::Zero();
  double yaw = 0.0;
  for (int i = 0; i < n; ++i) {
    poses.push_back(yaw_pose(p.x(), p.y(), yaw));
    const bool turn = (i + 1) % per_side == 0;
    p += step * Vec3(std::cos(yaw), std::sin(yaw), 0);
    if (turn) yaw += M_PI / 2;
  }
  return poses;
}

double position_error(const SE3& a, const SE3& b) {
  return (a.translation() - b.translation()).norm();
}

const Mat6 kOdometryInfo = information(0.1, 0.02);
const Mat6 kLoopInfo = information(0.05, 0.01);

// Odometry with a yaw bias and a scale error, chained from the true first pose; the graph
// holds the chain and one loop edge last -> first with the true relative pose.
struct DriftedSquare {
  std::vector<SE3> truth;
  std::vector<SE3> odometry;  // measured T_i_i+1
  PoseGraph graph;
  rmgs::loop::EdgeId loop_edge = 0;

  DriftedSquare(int n, const PoseGraphOptions& options = {})
      : truth(square(n, 10.0)), graph(options) {
    SE3 chained = truth[0];
    for (int i = 0; i < n; ++i) {
      graph.add_node(100 + i, chained);
      if (i + 1 == n) break;
      const SE3 rel = truth[i].inverse() * truth[i + 1];
      const SE3 meas(rel.rotation() * SO3::exp(Vec3(0, 0, 1.0 * M_PI / 180)),
                     1.02 * rel.translation());
      odometry.push_back(meas);
      chained = chained * meas;
    }
    for (int i = 0; i + 1 < n; ++i)
      graph.add_odometry_edge(100 + i, 100 + i + 1, odometry[i], kOdometryInfo);
    loop_edge = graph.add_loop_edge(100 + n - 1, 100, truth[n - 1].inverse() * truth[0], kLoopInfo);
  }
};

TEST(PoseGraph, SquareLoopClosesWithEachLoss) {
  for (const RobustLoss loss : {RobustLoss::kCauchy, RobustLoss::kHuber, RobustLoss::kNone}) {
    PoseGraphOptions options;
    options.loop_loss = loss;
    DriftedSquare s(16, options);
    const int last = 100 + 15;
    const double drift = position_error(s.graph.pose(last), s.truth[15]);
    double max_before = 0.0;
    for (int i = 0; i < 16; ++i)
      max_before = std::max(max_before, position_error(s.graph.pose(100 + i), s.truth[i]));
    ASSERT_GT(drift, 1.0);  // the chain really drifted

    const auto solution = s.graph.solve();
    EXPECT_TRUE(solution.report.converged) << solution.report.message;
    EXPECT_TRUE(solution.report.usable);
    EXPECT_LT(solution.report.final_cost, solution.report.initial_cost);
    EXPECT_EQ(solution.report.nodes, 16u);
    EXPECT_EQ(solution.report.edges, 16u);
    const double after = position_error(s.graph.pose(last), s.truth[15]);
    EXPECT_LE(after, 0.1 * drift) << "loss " << int(loss) << " drift " << drift;
    double max_after = 0.0;
    for (int i = 0; i < 16; ++i)
      max_after = std::max(max_after, position_error(s.graph.pose(100 + i), s.truth[i]));
    EXPECT_LT(max_after, 0.5 * max_before);
    // The anchor (first node) stays put.
    EXPECT_LT(position_error(s.graph.pose(100), s.truth[0]), 1e-12);
    EXPECT_LT(solution.nodes.at(100).T_correction.log().norm(), 1e-12);
  }
}

TEST(PoseGraph, CorrectionsCarryNodeContent) {
  DriftedSquare s(12);
  std::vector<SE3> before;
  for (int i = 0; i < 12; ++i)
    before.push_back(s.graph.pose(100 + i));
  const auto solution = s.graph.solve();
  ASSERT_EQ(solution.nodes.size(), 12u);
  const Vec3 p_node(0.3, -0.2, 1.5);  // a point that belongs to the node (a Gaussian mean)
  for (int i = 0; i < 12; ++i) {
    const auto& u = solution.nodes.at(100 + i);
    EXPECT_LT((u.T_world_node.matrix() - s.graph.pose(100 + i).matrix()).norm(), 1e-12);
    EXPECT_LT((u.T_correction * before[i] * p_node - u.T_world_node * p_node).norm(), 1e-9);
    EXPECT_LT((u.T_correction * before[i]).boxminus(u.T_world_node).norm(), 1e-9);
  }
}

TEST(PoseGraph, ChosenAnchorDoesNotMove) {
  DriftedSquare s(16);
  const SE3 anchor_before = s.graph.pose(108);
  s.graph.set_fixed(108);
  EXPECT_TRUE(s.graph.is_fixed(108));
  const auto solution = s.graph.solve();
  EXPECT_TRUE(solution.report.converged);
  EXPECT_EQ((s.graph.pose(108).matrix() - anchor_before.matrix()).norm(), 0.0);
  EXPECT_LT(solution.nodes.at(108).T_correction.log().norm(), 1e-12);
  // Node 100 is no longer the anchor: the component has a marked node.
  EXPECT_GT(solution.nodes.at(100).T_correction.log().norm(), 1e-3);
}

TEST(PoseGraph, ExactEdgesHaveZeroCost) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  PoseGraph graph;
  std::vector<SE3> poses;
  for (int i = 0; i < 8; ++i) {
    Vec6 xi;
    for (int k = 0; k < 6; ++k)
      xi[k] = 2.0 * g(rng);
    poses.push_back(SE3::exp(xi));
    graph.add_node(i, poses.back());
  }
  for (int i = 0; i < 8; ++i)
    graph.add_odometry_edge(i, (i + 1) % 8, poses[i].inverse() * poses[(i + 1) % 8], kOdometryInfo);
  graph.add_loop_edge(2, 6, poses[2].inverse() * poses[6], kLoopInfo);
  EXPECT_LT(graph.cost(), 1e-16);
  const auto solution = graph.solve();
  EXPECT_LT(solution.report.initial_cost, 1e-16);
  EXPECT_LT(solution.report.final_cost, 1e-16);
  for (int i = 0; i < 8; ++i)
    EXPECT_LT(graph.pose(i).boxminus(poses[i]).norm(), 1e-9) << i;
}

// The Ceres residual is the exact SE(3) log of core/se3.hpp: the initial cost Ceres reports
// equals ½ Σ ρ(χ²) computed with core::SE3, for large errors and a full information matrix.
TEST(PoseGraph, CeresCostMatchesSe3Log) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto random_xi = [&](double s) {
    Vec6 xi;
    for (int k = 0; k < 6; ++k)
      xi[k] = s * g(rng);
    return xi;
  };
  for (const RobustLoss loss : {RobustLoss::kCauchy, RobustLoss::kHuber, RobustLoss::kNone}) {
    PoseGraphOptions options;
    options.loop_loss = loss;
    options.loop_loss_scale = 2.0;
    PoseGraph graph(options);
    for (int i = 0; i < 6; ++i)
      graph.add_node(i, SE3::exp(random_xi(1.5)));
    Mat6 A;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c)
        A(r, c) = g(rng);
    const Mat6 info = A * A.transpose() + 0.5 * Mat6::Identity();
    for (int i = 0; i < 5; ++i)
      graph.add_odometry_edge(i, i + 1, SE3::exp(random_xi(0.8)), info);
    graph.add_loop_edge(0, 5, SE3::exp(random_xi(0.8)), info);
    graph.add_loop_edge(1, 4, SE3::exp(Vec6(0, 0, 0, 1e-9, 0, 0)), information(0.2, 0.1));
    const double expected = graph.cost();
    const auto solution = graph.solve();
    EXPECT_NEAR(solution.report.initial_cost, expected, 1e-9 * expected) << int(loss);
    EXPECT_LE(solution.report.final_cost, solution.report.initial_cost);
    EXPECT_NEAR(graph.cost(), solution.report.final_cost, 1e-9 * (1.0 + expected));
  }
}

// A false loop: the robust loss keeps its influence bounded; without it the graph is torn.
TEST(PoseGraph, FalseLoopHasBoundedInfluenceWithRobustLoss) {
  const std::vector<SE3> truth = square(16, 10.0);
  const auto displacement = [&](RobustLoss loss, double* false_chi2) {
    PoseGraphOptions options;
    options.loop_loss = loss;
    PoseGraph graph(options);
    for (int i = 0; i < 16; ++i)
      graph.add_node(i, truth[i]);
    for (int i = 0; i < 16; ++i)
      graph.add_odometry_edge(i, (i + 1) % 16, truth[i].inverse() * truth[(i + 1) % 16],
                              kOdometryInfo);
    // Claims node 8 (the far corner) is 1 m in front of node 0.
    const auto bad = graph.add_loop_edge(0, 8, yaw_pose(1.0, 0.0, 0.3), kLoopInfo);
    const auto solution = graph.solve();
    EXPECT_TRUE(solution.report.usable);
    double worst = 0.0;
    for (int i = 0; i < 16; ++i)
      worst = std::max(worst, position_error(graph.pose(i), truth[i]));
    *false_chi2 = graph.edge_chi2(bad);
    // Rejecting it after the fact restores the exact graph.
    EXPECT_TRUE(graph.remove_edge(bad));
    EXPECT_FALSE(graph.remove_edge(bad));
    graph.solve();
    for (int i = 0; i < 16; ++i)
      EXPECT_LT(position_error(graph.pose(i), truth[i]), 1e-6);
    return worst;
  };
  double chi2_none = 0, chi2_cauchy = 0, chi2_huber = 0;
  const double none = displacement(RobustLoss::kNone, &chi2_none);
  const double cauchy = displacement(RobustLoss::kCauchy, &chi2_cauchy);
  const double huber = displacement(RobustLoss::kHuber, &chi2_huber);
  EXPECT_GT(none, 3.0);  // plain least squares pulls the far corner most of the way
  EXPECT_LT(cauchy, 0.05 * none);
  EXPECT_LT(huber, 0.5 * none);
  // The rejected loop stays visibly inconsistent: far beyond the 99 % χ²₆ bound (16.8).
  EXPECT_GT(chi2_cauchy, 1000.0);
}

TEST(PoseGraph, EachComponentGetsAnAnchor) {
  PoseGraph graph;
  const std::vector<SE3> truth = square(8, 4.0);
  for (int i = 0; i < 8; ++i)
    graph.add_node(i, truth[i]);
  graph.add_node(50, yaw_pose(0, 0, 0));  // in no edge: untouched
  // Component {0..3} and component {4..7}, each with inconsistent (shifted) edges.
  for (int i = 0; i < 3; ++i)
    graph.add_odometry_edge(i, i + 1, yaw_pose(1, 0, 0) * truth[i].inverse() * truth[i + 1],
                            kOdometryInfo);
  for (int i = 4; i < 7; ++i)
    graph.add_odometry_edge(i + 1, i, truth[i + 1].inverse() * truth[i], kOdometryInfo);
  graph.add_loop_edge(4, 7, yaw_pose(0.5, 0, 0) * truth[4].inverse() * truth[7], kLoopInfo);
  const auto solution = graph.solve();
  EXPECT_TRUE(solution.report.converged) << solution.report.message;
  EXPECT_EQ(solution.report.nodes, 8u);
  EXPECT_EQ(solution.nodes.size(), 9u);
  EXPECT_EQ(solution.nodes.at(0).T_correction.log().norm(), 0.0);  // earliest of its component
  EXPECT_EQ(solution.nodes.at(4).T_correction.log().norm(), 0.0);
  EXPECT_EQ(solution.nodes.at(50).T_correction.log().norm(), 0.0);
  EXPECT_GT(solution.nodes.at(3).T_correction.log().norm(), 1.0);
  EXPECT_GT(solution.nodes.at(7).T_correction.log().norm(), 0.1);
}

TEST(PoseGraph, EmptyGraphSolves) {
  PoseGraph graph;
  EXPECT_TRUE(graph.solve().report.converged);
  graph.add_node(1, SE3());
  const auto solution = graph.solve();
  EXPECT_EQ(solution.nodes.size(), 1u);
  EXPECT_EQ(solution.report.edges, 0u);
}

template <class F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one naming: " << needle;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PoseGraph, RejectsBadInput) {
  PoseGraph graph;
  graph.add_node(1, SE3());
  graph.add_node(2, yaw_pose(1, 0, 0));
  const SE3 rel = yaw_pose(1, 0, 0);
  const Mat6 info = Mat6::Identity();
  expect_invalid([&] { graph.add_node(1, SE3()); }, "duplicate node 1");
  expect_invalid([&] { graph.add_node(3, SE3(SO3(), Vec3(NAN, 0, 0))); }, "non-finite pose");
  expect_invalid([&] { graph.add_odometry_edge(1, 42, rel, info); }, "unknown node 42");
  expect_invalid([&] { graph.add_loop_edge(42, 1, rel, info); }, "unknown node 42");
  expect_invalid([&] { graph.add_loop_edge(1, 1, rel, info); }, "two different nodes");
  expect_invalid([&] { graph.add_odometry_edge(1, 2, SE3(SO3(), Vec3(0, INFINITY, 0)), info); },
                 "measurement is not finite");
  Mat6 bad = info;
  bad(5, 5) = -1.0;
  expect_invalid([&] { graph.add_odometry_edge(1, 2, rel, bad); }, "not positive definite");
  expect_invalid([&] { graph.add_odometry_edge(1, 2, rel, Mat6::Zero()); },
                 "not positive definite");
  bad = info;
  bad(0, 3) = 0.5;
  expect_invalid([&] { graph.add_odometry_edge(1, 2, rel, bad); }, "not symmetric");
  bad = info;
  bad(2, 2) = NAN;
  expect_invalid([&] { graph.add_odometry_edge(1, 2, rel, bad); }, "not finite");
  expect_invalid([&] { graph.set_fixed(9); }, "unknown node 9");
  expect_invalid([&] { graph.pose(9); }, "unknown node 9");
  expect_invalid([&] { graph.edge(5); }, "unknown edge 5");
  EXPECT_EQ(graph.num_edges(), 0u);
  PoseGraphOptions options;
  options.loop_loss_scale = 0.0;
  expect_invalid([&] { PoseGraph g(options); }, "loop_loss_scale");
  rmgs::loop::PoseGraphSolveConfig config;
  config.max_iterations = 0;
  expect_invalid([&] { graph.solve(config); }, "max_iterations");
}

}  // namespace
