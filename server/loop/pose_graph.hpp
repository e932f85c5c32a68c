// The loop-closure pose graph (PAPER.md Sec. III-D; the paper uses GTSAM, we use Ceres):
// nodes are loopframes with poses T_world_node, edges are relative-pose measurements
// T_from_to (odometry between successive loopframes, loops from Gaussian-GICP), each with a
// 6x6 information matrix. solve() moves the nodes; the correction of a node,
// T_corr = T_new · T_old⁻¹, is the rigid world←world transform that carries what belonged to
// it (its Gaussian segment, its keyframes) from the old to the new estimate.
//
// Residual of an edge (the tangent convention of core/se3.hpp: ξ = [ρ; φ], translation
// first, perturbations on the right):
//     r = (T_from⁻¹ · T_to) ⊟ T_from_to = Log(T_from_to⁻¹ · T_from⁻¹ · T_to)   ∈ R⁶,
// the exact SE(3) logarithm of core::SE3::log(), so `information` is the inverse covariance
// of a right perturbation of the measurement: T_true = T_from_to · Exp(ξ), ξ ~ N(0, Λ⁻¹).
// The whitened residual is U r with Λ = Uᵀ U (Cholesky), the cost ½ Σ ρ(‖U r‖²) (Ceres).
//
// Gauge: every connected component of the graph keeps one node fixed: the nodes marked with
// set_fixed(), else the component's earliest-added node (so by default the first node).
//
// Not thread-safe: one owner (the loop-closure thread).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/se3.hpp"

namespace rmgs::loop {

enum class EdgeKind { kOdometry, kLoop };
enum class RobustLoss { kNone, kHuber, kCauchy };

struct PoseGraphOptions {
  // The loss on loop edges (odometry edges are always plain least squares): a false loop
  // that slipped past the registration checks gets bounded influence. Cauchy, because its
  // influence falls back toward zero for gross outliers (Huber's stays constant).
  RobustLoss loop_loss = RobustLoss::kCauchy;
  // The loss scale a, in whitened units (standard deviations of the edge's own covariance):
  // ρ(s) = a² log(1 + s / a²) for Cauchy, quadratic up to ‖U r‖ = a for Huber. 4.1 ≈ √χ²₆(0.99):
  // a loop residual inside the 99 % bound of its covariance keeps at least half its weight.
  // Roughly, with Cauchy a loop is closed when absorbing its error costs the odometry edges
  // less than about 2a² (in ½‖U r‖² units, 34 for the default); beyond that it is treated
  // as an outlier and barely moves the graph.
  double loop_loss_scale = 4.1;
  // Throws std::invalid_argument naming the field: loop_loss_scale <= 0 or not finite.
  void validate() const;
};

struct PoseGraphSolveConfig {
  int max_iterations = 100;           // Levenberg-Marquardt iterations
  int num_threads = 1;                // Ceres threads (Jacobian evaluation and linear solver)
  double function_tolerance = 1e-10;  // relative cost change that counts as converged
  // Throws std::invalid_argument naming the field: max_iterations < 1, num_threads < 1,
  // function_tolerance < 0 or not finite.
  void validate() const;
};

struct PoseGraphReport {
  double initial_cost = 0.0;  // ½ Σ ρ(‖U r‖²) before the solve
  double final_cost = 0.0;    // and after
  int iterations = 0;
  bool converged = false;  // Ceres terminated by a convergence test (not by max_iterations)
  bool usable = false;     // the poses were updated (false: Ceres failed, poses unchanged)
  double solve_time_s = 0.0;
  std::size_t nodes = 0;  // nodes in the problem (nodes in no edge are left out)
  std::size_t edges = 0;
  std::string message;  // Ceres' one-line report
};

struct NodeUpdate {
  core::SE3 T_world_node;  // after the solve
  core::SE3 T_correction;  // T_new · T_old⁻¹ (identity for nodes that did not move)
};

struct PoseGraphSolution {
  PoseGraphReport report;
  std::map<std::uint64_t, NodeUpdate> nodes;  // every node of the graph, by id
};

using EdgeId = std::uint64_t;

struct PoseGraphEdge {
  EdgeKind kind = EdgeKind::kOdometry;
  std::uint64_t from = 0, to = 0;
  core::SE3 T_from_to;
  core::Mat6 information = core::Mat6::Identity();
};

class PoseGraph {
 public:
  explicit PoseGraph(const PoseGraphOptions& options = {});

  // Adds node `id` (a loopframe's keyframe id) at T_world_node. Throws std::invalid_argument
  // for a duplicate id or a non-finite pose.
  void add_node(std::uint64_t id, const core::SE3& T_world_node);
  bool has_node(std::uint64_t id) const;
  std::size_t num_nodes() const { return nodes_.size(); }
  // The current estimate (the optimized one after solve()). Unknown id: std::invalid_argument.
  core::SE3 pose(std::uint64_t id) const;
  // Overwrites the estimate, e.g. to re-seed a node. Same errors as add_node / pose.
  void set_pose(std::uint64_t id, const core::SE3& T_world_node);
  // Holds the node fixed in every later solve (an anchor); several may be fixed. Unknown id:
  // std::invalid_argument.
  void set_fixed(std::uint64_t id, bool fixed = true);
  bool is_fixed(std::uint64_t id) const;

  // Adds the measurement T_from_to (maps points of node `to` into node `from`) with its 6x6
  // information in the ξ = [ρ; φ] order. Throws std::invalid_argument, naming what, for an
  // unknown node id, from == to, a non-finite measurement or information, or an information
  // matrix that is not symmetric positive definite. Returns the edge's id (never reused).
  EdgeId add_edge(EdgeKind kind, std::uint64_t from, std::uint64_t to, const core::SE3& T_from_to,
                  const core::Mat6& information);
  EdgeId add_odometry_edge(std::uint64_t from, std::uint64_t to, const core::SE3& T_from_to,
                           const core::Mat6& information) {
    return add_edge(EdgeKind::kOdometry, from, to, T_from_to, information);
  }
  EdgeId add_loop_edge(std::uint64_t from, std::uint64_t to, const core::SE3& T_from_to,
                       const core::Mat6& information) {
    return add_edge(EdgeKind::kLoop, from, to, T_from_to, information);
  }
  // Removes an edge (e.g. a loop rejected after the fact); false when there is none with
  // that id. Takes effect at the next solve().
  bool remove_edge(EdgeId id);
  bool has_edge(EdgeId id) const { return edges_.count(id) != 0; }
  const PoseGraphEdge& edge(EdgeId id) const;  // unknown id: std::invalid_argument
  std::size_t num_edges() const { return edges_.size(); }
  std::vector<EdgeId> edge_ids() const;  // ascending

  // The edge's unwhitened residual r (above) and its squared Mahalanobis norm ‖U r‖²
  // (no robust loss) at the current estimate: a loop whose χ² stays large after a solve
  // is inconsistent with the rest of the graph. Unknown id: std::invalid_argument.
  core::Vec6 edge_residual(EdgeId id) const;
  double edge_chi2(EdgeId id) const;
  // ½ Σ ρ(‖U r‖²) over all edges at the current estimate (the cost solve() minimizes).
  double cost() const;

  // Optimizes all nodes that appear in an edge (Levenberg-Marquardt, sparse Cholesky) and
  // stores the new estimate when Ceres reports a usable solution. Every node of the graph
  // is in the solution; corrections are relative to the estimate before this call.
  PoseGraphSolution solve(const PoseGraphSolveConfig& config = {});

 private:
  struct Node {
    double position[3];    // T_world_node translation, metres
    double quaternion[4];  // rotation, Eigen order x, y, z, w (EigenQuaternionManifold)
    bool fixed = false;
    std::size_t order = 0;  // insertion order, for the default anchor
  };
  static void store(Node& n, const core::SE3& T);
  static core::SE3 load(const Node& n);
  const Node& node(std::uint64_t id, const char* what) const;

  PoseGraphOptions options_;
  std::map<std::uint64_t, Node> nodes_;  // std::map: stable addresses for Ceres blocks
  std::map<EdgeId, PoseGraphEdge> edges_;
  EdgeId next_edge_id_ = 0;
};

// The rigid world←world correction T_new · T_old⁻¹ that carries a node's content from its
// old to its new pose estimate.
inline core::SE3 pose_correction(const core::SE3& T_old, const core::SE3& T_new) {
  return T_new * T_old.inverse();
}

}  // namespace rmgs::loop
