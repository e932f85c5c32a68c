#include "loop/pose_graph.hpp"

#include <ceres/ceres.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace rmgs::loop {

namespace {

using core::Mat6;
using core::SE3;
using core::Vec6;

bool finite_pose(const SE3& T) {
  return T.translation().allFinite() && T.rotation().quaternion().coeffs().allFinite();
}

// U with Λ = Uᵀ U, or throws naming the problem.
Mat6 whitening(const Mat6& information, const std::string& what) {
  if (!information.allFinite())
    throw std::invalid_argument(what + ": information matrix is not finite");
  const double asym = (information - information.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-9 * std::max(1.0, information.cwiseAbs().maxCoeff()))
    throw std::invalid_argument(what + ": information matrix is not symmetric");
  const Eigen::LLT<Mat6> llt(information);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument(what + ": information matrix is not positive definite");
  return llt.matrixU();
}

// The exact SE(3) logarithm of core::SE3::log() (ξ = [ρ; φ]) on a unit quaternion and a
// translation, templated for Ceres Jets.
template <class T>
void se3_log(Eigen::Quaternion<T> q, const Eigen::Matrix<T, 3, 1>& t, T* xi) {
  using std::atan2;
  using std::sqrt;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();  // same rotation, angle in [0, π]
  const T w = q.w();
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T n2 = v.squaredNorm();
  Eigen::Matrix<T, 3, 1> phi;
  T c;  // so3 Jl⁻¹(φ) = I − ½ φ^ + c (φ^)², c = 1/θ² − cot(θ/2) / (2θ)
  if (n2 < T(1e-6)) {
    // Series: θ/n = 2 atan(n/w)/n and c = 1/12 + θ²/720 + θ⁴/30240; exact Jacobians at 0.
    const T x2 = n2 / (w * w);
    phi = (T(2) / w) * (T(1) - x2 / T(3) + x2 * x2 / T(5)) * v;
    const T th2 = phi.squaredNorm();
    c = T(1.0 / 12.0) + th2 / T(720) + th2 * th2 / T(30240);
  } else {
    const T n = sqrt(n2);
    const T theta = T(2) * atan2(n, w);
    phi = (theta / n) * v;
    c = T(1) / (theta * theta) - w / (T(2) * theta * n);  // cot(θ/2) = w / n
  }
  const Eigen::Matrix<T, 3, 1> pxt = phi.cross(t);
  const Eigen::Matrix<T, 3, 1> rho = t - T(0.5) * pxt + c * phi.cross(pxt);
  for (int i = 0; i < 3; ++i) {
    xi[i] = rho[i];
    xi[3 + i] = phi[i];
  }
}

// r = Log(T_meas⁻¹ · T_a⁻¹ · T_b), whitened by U.
struct RelativePoseCost {
  RelativePoseCost(const SE3& T_meas, const Mat6& U)
      : q_meas_inv(T_meas.rotation().quaternion().conjugate()),
        t_meas(T_meas.translation()),
        U(U) {}

  template <class T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    using Q = Eigen::Quaternion<T>;
    const Eigen::Map<const V3> p_a(pa), p_b(pb);
    const Eigen::Map<const Q> q_a(qa), q_b(qb);
    const Q q_a_inv = q_a.conjugate();
    const V3 t_est = q_a_inv * (p_b - p_a);
    const Q q_est = q_a_inv * q_b;
    const Q q_mi = q_meas_inv.cast<T>();
    const Q q_err = q_mi * q_est;
    const V3 t_err = q_mi * (t_est - t_meas.cast<T>());
    Eigen::Matrix<T, 6, 1> r;
    se3_log(q_err, t_err, r.data());
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(residual);
    out = U.cast<T>() * r;
    return true;
  }

  Eigen::Quaterniond q_meas_inv;
  Eigen::Vector3d t_meas;
  Mat6 U;
};

double robust(RobustLoss loss, double a, double s) {
  const double a2 = a * a;
  switch (loss) {
    case RobustLoss::kNone:
      return s;
    case RobustLoss::kHuber:
      return s <= a2 ? s : 2.0 * a * std::sqrt(s) - a2;
    case RobustLoss::kCauchy:
      return a2 * std::log1p(s / a2);
  }
  return s;
}

struct DisjointSets {
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i)
      i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
  std::vector<std::size_t> parent;
};

}  // namespace

void PoseGraphOptions::validate() const {
  if (!std::isfinite(loop_loss_scale) || loop_loss_scale <= 0.0)
    throw std::invalid_argument("PoseGraphOptions.loop_loss_scale must be finite and > 0");
}

void PoseGraphSolveConfig::validate() const {
  if (max_iterations < 1)
    throw std::invalid_argument("PoseGraphSolveConfig.max_iterations must be >= 1");
  if (num_threads < 1) throw std::invalid_argument("PoseGraphSolveConfig.num_threads must be >= 1");
  if (!std::isfinite(function_tolerance) || function_tolerance < 0.0)
    throw std::invalid_argument("PoseGraphSolveConfig.function_tolerance must be finite and >= 0");
}

PoseGraph::PoseGraph(const PoseGraphOptions& options) : options_(options) {
  options_.validate();
}

void PoseGraph::store(Node& n, const SE3& T) {
  const Eigen::Quaterniond q = T.rotation().quaternion().normalized();
  for (int i = 0; i < 3; ++i)
    n.position[i] = T.translation()[i];
  for (int i = 0; i < 4; ++i)
    n.quaternion[i] = q.coeffs()[i];
}

SE3 PoseGraph::load(const Node& n) {
  return SE3(core::SO3(Eigen::Quaterniond(n.quaternion)),
             core::Vec3(Eigen::Map<const core::Vec3>(n.position)));
}

const PoseGraph::Node& PoseGraph::node(std::uint64_t id, const char* what) const {
  const auto it = nodes_.find(id);
  if (it == nodes_.end())
    throw std::invalid_argument(std::string("PoseGraph::") + what + ": unknown node " +
                                std::to_string(id));
  return it->second;
}

void PoseGraph::add_node(std::uint64_t id, const SE3& T_world_node) {
  if (nodes_.count(id))
    throw std::invalid_argument("PoseGraph::add_node: duplicate node " + std::to_string(id));
  if (!finite_pose(T_world_node))
    throw std::invalid_argument("PoseGraph::add_node: node " + std::to_string(id) +
                                " has a non-finite pose");
  Node n;
  store(n, T_world_node);
  n.order = nodes_.size();
  nodes_.emplace(id, n);
}

bool PoseGraph::has_node(std::uint64_t id) const {
  return nodes_.count(id) != 0;
}

SE3 PoseGraph::pose(std::uint64_t id) const {
  return load(node(id, "pose"));
}

void PoseGraph::set_pose(std::uint64_t id, const SE3& T_world_node) {
  node(id, "set_pose");
  if (!finite_pose(T_world_node))
    throw std::invalid_argument("PoseGraph::set_pose: node " + std::to_string(id) +
                                " gets a non-finite pose");
  store(nodes_.at(id), T_world_node);
}

void PoseGraph::set_fixed(std::uint64_t id, bool fixed) {
  node(id, "set_fixed");
  nodes_.at(id).fixed = fixed;
}

bool PoseGraph::is_fixed(std::uint64_t id) const {
  return node(id, "is_fixed").fixed;
}

EdgeId PoseGraph::add_edge(EdgeKind kind, std::uint64_t from, std::uint64_t to,
                           const SE3& T_from_to, const Mat6& information) {
  const std::string what = std::string("PoseGraph::add_edge (") +
                           (kind == EdgeKind::kLoop ? "loop " : "odometry ") +
                           std::to_string(from) + " -> " + std::to_string(to) + ")";
  if (!nodes_.count(from))
    throw std::invalid_argument(what + ": unknown node " + std::to_string(from));
  if (!nodes_.count(to)) throw std::invalid_argument(what + ": unknown node " + std::to_string(to));
  if (from == to) throw std::invalid_argument(what + ": an edge needs two different nodes");
  if (!finite_pose(T_from_to)) throw std::invalid_argument(what + ": measurement is not finite");
  whitening(information, what);
  const EdgeId id = next_edge_id_++;
  edges_.emplace(id, PoseGraphEdge{kind, from, to, T_from_to, information});
  return id;
}

bool PoseGraph::remove_edge(EdgeId id) {
  return edges_.erase(id) != 0;
}

const PoseGraphEdge& PoseGraph::edge(EdgeId id) const {
  const auto it = edges_.find(id);
  if (it == edges_.end())
    throw std::invalid_argument("PoseGraph::edge: unknown edge " + std::to_string(id));
  return it->second;
}

std::vector<EdgeId> PoseGraph::edge_ids() const {
  std::vector<EdgeId> ids;
  ids.reserve(edges_.size());
  for (const auto& [id, e] : edges_)
    ids.push_back(id);
  return ids;
}

Vec6 PoseGraph::edge_residual(EdgeId id) const {
  const PoseGraphEdge& e = edge(id);
  const SE3 T_est = load(nodes_.at(e.from)).inverse() * load(nodes_.at(e.to));
  return T_est.boxminus(e.T_from_to);
}

double PoseGraph::edge_chi2(EdgeId id) const {
  const Vec6 r = edge_residual(id);
  return r.dot(edge(id).information * r);
}

double PoseGraph::cost() const {
  double total = 0.0;
  for (const auto& [id, e] : edges_) {
    const double s = edge_chi2(id);
    total +=
        0.5 *
        (e.kind == EdgeKind::kLoop ? robust(options_.loop_loss, options_.loop_loss_scale, s) : s);
  }
  return total;
}

PoseGraphSolution PoseGraph::solve(const PoseGraphSolveConfig& config) {
  config.validate();
  PoseGraphSolution solution;
  const std::map<std::uint64_t, Node> params_before = nodes_;
  std::map<std::uint64_t, SE3> before;
  for (const auto& [id, n] : nodes_)
    before.emplace(id, load(n));

  ceres::Problem problem;
  std::vector<std::uint64_t> ids;  // nodes in the problem, indexed for the gauge search
  std::map<std::uint64_t, std::size_t> index;
  const auto add_block = [&](std::uint64_t id) {
    if (index.count(id)) return;
    index.emplace(id, ids.size());
    ids.push_back(id);
    Node& n = nodes_.at(id);
    problem.AddParameterBlock(n.position, 3);
    problem.AddParameterBlock(n.quaternion, 4, new ceres::EigenQuaternionManifold);
  };
  for (const auto& [eid, e] : edges_) {
    add_block(e.from);
    add_block(e.to);
    ceres::LossFunction* loss = nullptr;
    if (e.kind == EdgeKind::kLoop) {
      if (options_.loop_loss == RobustLoss::kHuber)
        loss = new ceres::HuberLoss(options_.loop_loss_scale);
      else if (options_.loop_loss == RobustLoss::kCauchy)
        loss = new ceres::CauchyLoss(options_.loop_loss_scale);
    }
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 3, 4, 3, 4>(
        new RelativePoseCost(e.T_from_to, whitening(e.information, "PoseGraph::solve")));
    Node& a = nodes_.at(e.from);
    Node& b = nodes_.at(e.to);
    problem.AddResidualBlock(cost, loss, a.position, a.quaternion, b.position, b.quaternion);
  }

  // Gauge: one fixed node per connected component (the marked ones, else the earliest added).
  DisjointSets sets(ids.size());
  for (const auto& [eid, e] : edges_)
    sets.join(index.at(e.from), index.at(e.to));
  std::map<std::size_t, std::uint64_t> anchor_of_root;  // roots without a marked node
  std::vector<bool> root_has_fixed(ids.size(), false);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (nodes_.at(ids[i]).fixed) root_has_fixed[sets.find(i)] = true;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::size_t root = sets.find(i);
    if (root_has_fixed[root]) continue;
    auto it = anchor_of_root.find(root);
    if (it == anchor_of_root.end() || nodes_.at(ids[i]).order < nodes_.at(it->second).order)
      anchor_of_root[root] = ids[i];
  }
  const auto hold = [&](std::uint64_t id) {
    Node& n = nodes_.at(id);
    problem.SetParameterBlockConstant(n.position);
    problem.SetParameterBlockConstant(n.quaternion);
  };
  for (const std::uint64_t id : ids)
    if (nodes_.at(id).fixed) hold(id);
  for (const auto& [root, id] : anchor_of_root)
    hold(id);

  PoseGraphReport& report = solution.report;
  report.nodes = ids.size();
  report.edges = edges_.size();
  if (!edges_.empty()) {
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    std::string why;
    if (!options.IsValid(&why)) options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.max_num_iterations = config.max_iterations;
    options.num_threads = config.num_threads;
    options.function_tolerance = config.function_tolerance;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    report.initial_cost = summary.initial_cost;
    report.final_cost = summary.final_cost;
    // iterations[0] is the starting point.
    report.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
    report.converged = summary.termination_type == ceres::CONVERGENCE;
    report.usable = summary.IsSolutionUsable();
    report.solve_time_s = summary.total_time_in_seconds;
    report.message = summary.BriefReport();
    if (!report.usable)  // restore in place: the problem still points at these arrays
      for (auto& [id, n] : nodes_)
        n = params_before.at(id);
  } else {
    report.converged = report.usable = true;
  }
  for (auto& [id, n] : nodes_) {
    const Node& old = params_before.at(id);
    const bool moved = !std::equal(n.position, n.position + 3, old.position) ||
                       !std::equal(n.quaternion, n.quaternion + 4, old.quaternion);
    const SE3 T_new = load(n);
    if (moved) store(n, T_new);  // renormalize the quaternion for the next solve
    // Exactly the identity for a node that did not move (fixed, or in no edge).
    solution.nodes.emplace(
        id, NodeUpdate{T_new, moved ? pose_correction(before.at(id), T_new) : SE3()});
  }
  return solution;
}

}  // namespace rmgs::loop
