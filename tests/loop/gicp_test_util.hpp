// Shared by the Gaussian-GICP tests: synthetic scenes, the real small_gicp pair, and
// Gaussians built from a cloud's covariances.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/registration_io.hpp"
#include "map/gaussians.hpp"

namespace rmgs::loop::test {

// A room with furniture: floor, three walls and two boxes, sampled uniformly (no noise),
// so that every direction of SE(3) is constrained. About `n` points.
inline std::vector<Eigen::Vector3d> room_scene(std::size_t n, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(n);
  const auto box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::size_t m) {
    // m points on the box's five faces other than the bottom.
    for (std::size_t i = 0; i < m; ++i) {
      Eigen::Vector3d p(lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()),
                        lo.z() + u(rng) * (hi.z() - lo.z()));
      const int face = static_cast<int>(u(rng) * 5);
      if (face == 0) p.z() = hi.z();
      if (face == 1) p.x() = lo.x();
      if (face == 2) p.x() = hi.x();
      if (face == 3) p.y() = lo.y();
      if (face == 4) p.y() = hi.y();
      pts.push_back(p);
    }
  };
  const std::size_t q = n / 6;
  for (std::size_t i = 0; i < q; ++i)
    pts.emplace_back(10 * u(rng), 8 * u(rng), 0.0);  // floor
  for (std::size_t i = 0; i < q; ++i)
    pts.emplace_back(0.0, 8 * u(rng), 3 * u(rng));  // walls
  for (std::size_t i = 0; i < q; ++i)
    pts.emplace_back(10 * u(rng), 0.0, 3 * u(rng));
  for (std::size_t i = 0; i < q; ++i)
    pts.emplace_back(10.0, 8 * u(rng), 3 * u(rng));
  box({2, 2, 0}, {3.5, 3, 1.2}, q);
  box({6, 4.5, 0}, {7, 6.5, 0.8}, n - 5 * q);
  return pts;
}

inline std::vector<Eigen::Vector3d> transformed(const core::SE3& T,
                                                const std::vector<Eigen::Vector3d>& pts) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(pts.size());
  for (const auto& p : pts)
    out.push_back(T * p);
  return out;
}

inline core::SE3 pose(double tx, double ty, double tz, double rx_deg, double ry_deg,
                      double rz_deg) {
  const double k = M_PI / 180.0;
  return core::SE3(core::SO3::exp(Eigen::Vector3d(rx_deg, ry_deg, rz_deg) * k),
                   Eigen::Vector3d(tx, ty, tz));
}

// The real LiDAR pair of small_gicp (../shared/data), or nothing when absent.
struct RealPair {
  std::vector<Eigen::Vector3d> source, target;
  core::SE3 T_target_source;
};

inline std::string real_pair_dir() {
  return std::string(RMGS_SHARED_DATA) + "/real/lidar_pair_small_gicp";
}

inline bool load_real_pair(RealPair& pair) {
  const std::string dir = real_pair_dir();
  if (!std::ifstream(dir + "/source.ply") || !std::ifstream(dir + "/target.ply") ||
      !std::ifstream(dir + "/T_target_source.txt"))
    return false;
  pair.source = read_point_cloud(dir + "/source.ply");
  pair.target = read_point_cloud(dir + "/target.ply");
  pair.T_target_source = read_transform(dir + "/T_target_source.txt");
  return true;
}

// Gaussians whose covariances are those of `cloud` (eigenvectors → rotation, eigenvalues →
// squared scales): the map's representation of the same geometry.
inline map::Gaussians gaussians_from_cloud(const RegistrationCloud& cloud) {
  map::Gaussians g;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cloud.covariances[i]);
    Eigen::Matrix3d V = es.eigenvectors();
    if (V.determinant() < 0) V.col(0) = -V.col(0);  // a rotation, not a reflection
    const Eigen::Quaterniond q(V);
    const Eigen::Vector3d log_scale = 0.5 * es.eigenvalues().cwiseMax(1e-12).array().log();
    g.push_back(cloud.means[i].cast<float>(), log_scale.cast<float>(),
                Eigen::Vector4f(static_cast<float>(q.w()), static_cast<float>(q.x()),
                                static_cast<float>(q.y()), static_cast<float>(q.z())),
                0.0f);
  }
  return g;
}

}  // namespace rmgs::loop::test
