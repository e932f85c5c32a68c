#include "mapping/voxel_pca.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace rmgs::mapping {

VoxelPcaConfig parse_voxel_pca_config(const core::ConfigNode& s) {
  VoxelPcaConfig c;
  c.voxel_size_m = s.get_in_range<double>("voxel_size_m", c.voxel_size_m, 1e-3, 100.0);
  c.max_depth = s.get_in_range<int>("max_depth", c.max_depth, 0, 10);
  // Three points are the fewest with a defined plane; fewer makes every PCA degenerate.
  c.min_points = s.get_in_range<int>("min_points", c.min_points, 3, 1000000);
  c.tau_p_m2 = s.get_in_range<double>("tau_p_m2", c.tau_p_m2, 0.0, 100.0);
  c.tau_l = s.get_in_range<double>("tau_l", c.tau_l, 1.0, 1e12);
  c.reliability_max_trace =
      s.get_in_range<double>("reliability_max_trace", c.reliability_max_trace, 0.0, 1e6);
  c.eigen_floor_m2 = s.get_in_range<double>("eigen_floor_m2", c.eigen_floor_m2, 1e-30, 1.0);
  s.check_no_unknown_keys();
  return c;
}

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

struct KeyHash {
  std::size_t operator()(const Eigen::Vector3i& k) const {
    // Large odd multipliers spread neighbouring keys (VoxelMap's hash idea, own constants).
    const uint64_t h = uint64_t(uint32_t(k.x())) * 73856093ull ^
                       uint64_t(uint32_t(k.y())) * 19349669ull ^
                       uint64_t(uint32_t(k.z())) * 83492791ull;
    return std::size_t(h ^ (h >> 29));
  }
};
struct KeyEq {
  bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
};

class Builder {
 public:
  Builder(const std::vector<map::WorldPoint>& cloud, const VoxelPcaConfig& cfg, VoxelPcaResult* out)
      : cloud_(cloud), cfg_(cfg), out_(*out) {}

  // Leaf or split, over order_[begin, end) (point indices of one (sub)voxel).
  void process(std::size_t begin, std::size_t end, const Vec3& centre, double size, int depth,
               const Eigen::Vector3i& root_key) {
    const int n = static_cast<int>(end - begin);
    VoxelRecord r;
    r.root_key = root_key;
    r.centre = centre;
    r.size_m = size;
    r.depth = depth;
    r.num_points = n;
    const double inv_n = 1.0 / n;
    for (std::size_t j = begin; j < end; ++j)
      r.mu += cloud_[order_[j]].p;
    r.mu *= inv_n;
    if (n >= cfg_.min_points) {
      r.has_pca = true;
      for (std::size_t j = begin; j < end; ++j) {
        const Vec3 e = cloud_[order_[j]].p - r.mu;
        r.cov.noalias() += e * e.transpose();
      }
      r.cov *= inv_n;
      const Eigen::SelfAdjointEigenSolver<Mat3> es(r.cov);  // ascending eigenvalues
      r.eigenvalues = es.eigenvalues();
      r.eigenvectors = es.eigenvectors();
      // A proper rotation for R_pca: flipping v_max changes no eigen-relation.
      if (r.eigenvectors.determinant() < 0) r.eigenvectors.col(2) *= -1.0;
      r.cls = classify(r.eigenvalues);
      if (r.cls == VoxelClass::kUnreliable && depth < cfg_.max_depth) {
        split(begin, end, centre, size, depth, root_key);
        return;
      }
    }
    if (r.cls != VoxelClass::kUnreliable) descriptor(begin, end, &r);
    emit(begin, end, r);
  }

  std::vector<std::size_t> order_;  // point indices grouped by voxel

 private:
  VoxelClass classify(const Vec3& lam) const {
    const bool planar = lam(0) < cfg_.tau_p_m2;
    // λ_max > τl λ_min (no division: λ_min may be 0).
    const bool linear = lam(2) > cfg_.tau_l * lam(0);
    if (planar && !(linear && lam(1) * lam(1) < lam(0) * lam(2))) return VoxelClass::kPlanar;
    if (linear) return VoxelClass::kLinear;
    return VoxelClass::kUnreliable;
  }

  // g and Σg = Σ_i J_i Σ_i J_iᵀ, J_i = [V F_i; I/N] (header). Blocks: direction
  // Σ A_i Σ_i A_iᵀ with A_i = V F_i, cross Σ A_i Σ_i / N, mean Σ Σ_i / N².
  void descriptor(std::size_t begin, std::size_t end, VoxelRecord* rec) const {
    VoxelRecord& r = *rec;
    const int k = r.cls == VoxelClass::kPlanar ? 0 : 2;
    const int m1 = k == 0 ? 1 : 0, m2 = k == 0 ? 2 : 1;
    const Mat3& V = r.eigenvectors;
    const Vec3 vk = V.col(k);
    r.g.head<3>() = vk;
    r.g.tail<3>() = r.mu;
    const double n = static_cast<double>(end - begin);
    const double gap1 = r.eigenvalues(k) - r.eigenvalues(m1);
    const double gap2 = r.eigenvalues(k) - r.eigenvalues(m2);
    // Equal eigenvalues leave v_k undefined (unbounded first-order covariance).
    const double tiny = 1e-12 * std::max(r.eigenvalues(2), std::numeric_limits<double>::min());
    if (std::abs(gap1) <= tiny || std::abs(gap2) <= tiny) {
      const double inf = std::numeric_limits<double>::infinity();
      for (int i = 0; i < 3; ++i)
        r.sigma_g(i, i) = inf;
      r.direction_trace = inf;
      r.reliable = false;
      return;
    }
    // Row m of F_i is e_iᵀ M_m, M_m symmetric, so V F_i = v_m1 (M_m1 e_i)ᵀ + v_m2 (M_m2 e_i)ᵀ.
    const Mat3 M1 = (V.col(m1) * vk.transpose() + vk * V.col(m1).transpose()) / (n * gap1);
    const Mat3 M2 = (V.col(m2) * vk.transpose() + vk * V.col(m2).transpose()) / (n * gap2);
    Mat3 dir = Mat3::Zero(), cross = Mat3::Zero(), sum_cov = Mat3::Zero();
    for (std::size_t j = begin; j < end; ++j) {
      const map::WorldPoint& q = cloud_[order_[j]];
      const Vec3 e = q.p - r.mu;
      const Mat3 A = V.col(m1) * (M1 * e).transpose() + V.col(m2) * (M2 * e).transpose();
      const Mat3 AS = A * q.cov;
      dir.noalias() += AS * A.transpose();
      cross += AS;
      sum_cov += q.cov;
    }
    r.sigma_g.topLeftCorner<3, 3>() = dir;
    r.sigma_g.topRightCorner<3, 3>() = cross / n;
    r.sigma_g.bottomLeftCorner<3, 3>() = (cross / n).transpose();
    r.sigma_g.bottomRightCorner<3, 3>() = sum_cov / (n * n);
    r.direction_trace = dir.trace();
    r.reliable = r.direction_trace < cfg_.reliability_max_trace;
  }

  void split(std::size_t begin, std::size_t end, const Vec3& centre, double size, int depth,
             const Eigen::Vector3i& root_key) {
    // Stable counting sort of the range into octants (bit 0: x ≥ cx, 1: y, 2: z).
    std::size_t count[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    scratch_.resize(end - begin);
    octant_.resize(end - begin);
    for (std::size_t j = begin; j < end; ++j) {
      const Vec3& p = cloud_[order_[j]].p;
      const int o = (p.x() >= centre.x()) | (p.y() >= centre.y()) << 1 | (p.z() >= centre.z()) << 2;
      octant_[j - begin] = static_cast<uint8_t>(o);
      ++count[o];
    }
    std::size_t start[9];
    start[0] = 0;
    for (int o = 0; o < 8; ++o)
      start[o + 1] = start[o] + count[o];
    std::size_t fill[8];
    for (int o = 0; o < 8; ++o)
      fill[o] = start[o];
    for (std::size_t j = begin; j < end; ++j)
      scratch_[fill[octant_[j - begin]]++] = order_[j];
    std::copy(scratch_.begin(), scratch_.begin() + (end - begin), order_.begin() + begin);
    const double h = 0.25 * size;  // child centre offset: a quarter of the parent edge
    for (int o = 0; o < 8; ++o) {
      if (count[o] == 0) continue;
      const Vec3 c = centre + Vec3((o & 1) ? h : -h, (o & 2) ? h : -h, (o & 4) ? h : -h);
      process(begin + start[o], begin + start[o + 1], c, 0.5 * size, depth + 1, root_key);
    }
  }

  void emit(std::size_t begin, std::size_t end, const VoxelRecord& r) {
    const int id = static_cast<int>(out_.voxels.size());
    Vec3 log_scale;
    Eigen::Vector4d q_wxyz(1, 0, 0, 0);
    if (r.has_pca) {
      for (int i = 0; i < 3; ++i)
        log_scale(i) = 0.5 * std::log(std::max(r.eigenvalues(i), cfg_.eigen_floor_m2));
      const Eigen::Quaterniond q(r.eigenvectors);
      q_wxyz << q.w(), q.x(), q.y(), q.z();
      q_wxyz.normalize();
    } else {
      log_scale.setConstant(0.5 * std::log(cfg_.eigen_floor_m2));
    }
    const uint8_t m = r.reliable ? 1 : 0;
    for (std::size_t j = begin; j < end; ++j) {
      PointPrior& pp = out_.points[order_[j]];
      pp.rotation_wxyz = q_wxyz;
      pp.log_scale = log_scale;
      pp.m = m;
      pp.voxel = id;
    }
    const std::size_t n = end - begin;
    switch (r.cls) {
      case VoxelClass::kPlanar:
        ++out_.planar_voxels;
        out_.planar_points += n;
        break;
      case VoxelClass::kLinear:
        ++out_.linear_voxels;
        out_.linear_points += n;
        break;
      case VoxelClass::kUnreliable:
        ++out_.unreliable_voxels;
        out_.unreliable_points += n;
        break;
    }
    if (m) out_.reliable_points += n;
    out_.voxels.push_back(r);
  }

  const std::vector<map::WorldPoint>& cloud_;
  const VoxelPcaConfig& cfg_;
  VoxelPcaResult& out_;
  std::vector<std::size_t> scratch_;
  std::vector<uint8_t> octant_;
};

}  // namespace

VoxelPcaResult compute_voxel_pca(const std::vector<map::WorldPoint>& cloud,
                                 const VoxelPcaConfig& cfg) {
  VoxelPcaResult out;
  compute_voxel_pca(cloud, cfg, &out);
  return out;
}

void compute_voxel_pca(const std::vector<map::WorldPoint>& cloud, const VoxelPcaConfig& cfg,
                       VoxelPcaResult* result) {
  VoxelPcaResult& out = *result;
  out.points.resize(cloud.size());  // every field is overwritten below
  out.voxels.clear();
  out.planar_voxels = out.linear_voxels = out.unreliable_voxels = 0;
  out.planar_points = out.linear_points = out.unreliable_points = out.reliable_points = 0;
  const double inv_size = 1.0 / cfg.voxel_size_m;
  // Root voxel of every usable point; keys beyond int range cannot be hashed and are skipped
  // with the non-finite points (voxel = -1, m = 0).
  constexpr double kMaxKey = 1e9;
  std::unordered_map<Eigen::Vector3i, int, KeyHash, KeyEq> roots;
  roots.reserve(cloud.size() / 8 + 1);
  std::vector<Eigen::Vector3i> root_keys;
  std::vector<int> root_of(cloud.size(), -1);
  std::vector<std::size_t> count;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const map::WorldPoint& w = cloud[i];
    PointPrior& pp = out.points[i];
    pp.p = w.p;
    pp.rgb = w.rgb;
    pp.colored = w.colored;
    pp.rotation_wxyz = Eigen::Vector4d(1, 0, 0, 0);
    pp.log_scale.setConstant(0.5 * std::log(cfg.eigen_floor_m2));
    pp.m = 0;
    pp.voxel = -1;
    const Vec3 s = w.p * inv_size;
    if (!s.allFinite() || s.cwiseAbs().maxCoeff() > kMaxKey) continue;
    const Eigen::Vector3i key(int(std::floor(s.x())), int(std::floor(s.y())),
                              int(std::floor(s.z())));
    const auto [it, added] = roots.emplace(key, int(root_keys.size()));
    if (added) {
      root_keys.push_back(key);
      count.push_back(0);
    }
    root_of[i] = it->second;
    ++count[it->second];
  }
  // Group the point indices by root voxel (stable, so each voxel keeps input order).
  std::vector<std::size_t> start(root_keys.size() + 1, 0);
  for (std::size_t r = 0; r < root_keys.size(); ++r)
    start[r + 1] = start[r] + count[r];
  // Most roots stay one leaf; twice the root count covers typical splitting so the (large)
  // records are rarely copied while the vector grows.
  out.voxels.reserve(2 * root_keys.size());
  Builder b(cloud, cfg, &out);
  b.order_.resize(start.back());
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (root_of[i] >= 0) b.order_[fill[root_of[i]]++] = i;
  for (std::size_t r = 0; r < root_keys.size(); ++r) {
    const Vec3 centre = (root_keys[r].cast<double>() + Vec3::Constant(0.5)) * cfg.voxel_size_m;
    b.process(start[r], start[r + 1], centre, cfg.voxel_size_m, 0, root_keys[r]);
  }
}

}  // namespace rmgs::mapping
