#include "loop/registration_cloud.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "loop/point_index.hpp"

namespace rmgs::loop {
namespace {

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

[[noreturn]] void fail(const std::string& message) {
  throw std::invalid_argument(message);
}

// Σ = R diag(λ) Rᵀ with the regularization applied to the known eigen-decomposition (a
// Gaussian's rotation columns are its eigenvectors: no solver needed).
Eigen::Matrix3d compose(const Eigen::Matrix3d& R, Eigen::Vector3d eigenvalues,
                        const CovarianceOptions& o) {
  if (o.regularize) {
    int smallest = 0;
    eigenvalues.minCoeff(&smallest);
    eigenvalues.setConstant(kPlaneEigenvalue);
    eigenvalues[smallest] = kNormalEigenvalue;
  } else {
    eigenvalues = eigenvalues.cwiseMax(o.min_eigenvalue_m2);
  }
  return R * eigenvalues.asDiagonal() * R.transpose();
}

void append_gaussian(const map::Gaussians& g, std::size_t i, const CovarianceOptions& o,
                     RegistrationCloud& out) {
  const Eigen::Vector3d mean = g.means[i].cast<double>();
  const Eigen::Vector3d log_scale = g.log_scales[i].cast<double>();
  const Eigen::Vector4d wxyz = g.rotations[i].cast<double>();
  if (!finite(mean) || !finite(log_scale) || !wxyz.allFinite())
    fail("cloud_from_gaussians: Gaussian " + std::to_string(i) + " has a non-finite value");
  const double norm = wxyz.norm();
  if (!(norm > 1e-12))
    fail("cloud_from_gaussians: Gaussian " + std::to_string(i) + " has a zero quaternion");
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized().toRotationMatrix();
  // exp(2·log_scale) can overflow for absurd scales; that is not a usable Gaussian either.
  const Eigen::Vector3d variances = (2.0 * log_scale).array().exp().matrix();
  if (!finite(variances))
    fail("cloud_from_gaussians: Gaussian " + std::to_string(i) + " has an overflowing scale");
  out.means.push_back(mean);
  out.covariances.push_back(compose(R, variances, o));
}

}  // namespace

void RegistrationCloud::check_valid(const char* what) const {
  if (means.empty()) fail(std::string(what) + ": the cloud is empty");
  if (means.size() != covariances.size())
    fail(std::string(what) + ": " + std::to_string(means.size()) + " means but " +
         std::to_string(covariances.size()) + " covariances");
  for (std::size_t i = 0; i < means.size(); ++i)
    if (!means[i].allFinite() || !covariances[i].allFinite())
      fail(std::string(what) + ": element " + std::to_string(i) + " has a non-finite value");
}

void CovarianceOptions::validate() const {
  if (k_neighbors < 3)
    fail("CovarianceOptions.k_neighbors must be >= 3, got " + std::to_string(k_neighbors));
  if (!(min_eigenvalue_m2 > 0) || !std::isfinite(min_eigenvalue_m2))
    fail("CovarianceOptions.min_eigenvalue_m2 must be finite and > 0");
}

Eigen::Matrix3d regularize_plane(const Eigen::Matrix3d& covariance) {
  // Eigenvalues come sorted ascending: column 0 is the normal.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(covariance);
  const Eigen::Vector3d values(kNormalEigenvalue, kPlaneEigenvalue, kPlaneEigenvalue);
  return es.eigenvectors() * values.asDiagonal() * es.eigenvectors().transpose();
}

Eigen::Matrix3d floor_eigenvalues(const Eigen::Matrix3d& covariance, double min_eigenvalue) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(covariance);
  const Eigen::Vector3d values = es.eigenvalues().cwiseMax(min_eigenvalue);
  return es.eigenvectors() * values.asDiagonal() * es.eigenvectors().transpose();
}

RegistrationCloud cloud_from_gaussians(const map::Gaussians& gaussians,
                                       const CovarianceOptions& options) {
  options.validate();
  gaussians.check_consistent();
  if (gaussians.size() == 0) fail("cloud_from_gaussians: no Gaussians");
  RegistrationCloud out;
  out.means.reserve(gaussians.size());
  out.covariances.reserve(gaussians.size());
  for (std::size_t i = 0; i < gaussians.size(); ++i)
    append_gaussian(gaussians, i, options, out);
  return out;
}

RegistrationCloud cloud_from_gaussians(const map::Gaussians& gaussians,
                                       const std::vector<std::size_t>& indices,
                                       const CovarianceOptions& options) {
  options.validate();
  gaussians.check_consistent();
  if (indices.empty()) fail("cloud_from_gaussians: no indices");
  RegistrationCloud out;
  out.means.reserve(indices.size());
  out.covariances.reserve(indices.size());
  for (const std::size_t i : indices) {
    if (i >= gaussians.size())
      fail("cloud_from_gaussians: index " + std::to_string(i) + " out of range (" +
           std::to_string(gaussians.size()) + " Gaussians)");
    append_gaussian(gaussians, i, options, out);
  }
  return out;
}

RegistrationCloud cloud_from_points(const std::vector<Eigen::Vector3d>& points,
                                    const CovarianceOptions& options) {
  options.validate();
  if (points.size() < 3)
    fail("cloud_from_points: needs at least 3 points, got " + std::to_string(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!finite(points[i]))
      fail("cloud_from_points: point " + std::to_string(i) + " has a non-finite coordinate");

  const detail::PointIndex index(points);
  const int k = static_cast<int>(std::min<std::size_t>(options.k_neighbors, points.size()));
  RegistrationCloud out;
  out.means = points;
  out.covariances.resize(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256), [&](const auto& r) {
    std::vector<int> nn;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      index.k_nearest(points[i], k, nn, d2);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const int j : nn)
        mean += points[static_cast<std::size_t>(j)];
      mean /= static_cast<double>(nn.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const int j : nn) {
        const Eigen::Vector3d d = points[static_cast<std::size_t>(j)] - mean;
        cov.noalias() += d * d.transpose();
      }
      cov /= static_cast<double>(nn.size());
      out.covariances[i] = options.regularize ? regularize_plane(cov)
                                              : floor_eigenvalues(cov, options.min_eigenvalue_m2);
    }
  });
  return out;
}

namespace {

// 21 bits per axis covers ±1e6 voxels, i.e. ±100 km at 5 cm: ample for one registration.
std::uint64_t voxel_key(const Eigen::Vector3d& p, double voxel_m) {
  const auto c = [&](double x) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / voxel_m)) &
                                      0x1FFFFF);
  };
  return (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
}

void check_voxel(double voxel_m, const char* what) {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m))
    fail(std::string(what) + ": voxel_m must be finite and > 0");
}

}  // namespace

std::vector<Eigen::Vector3d> voxel_downsample(const std::vector<Eigen::Vector3d>& points,
                                              double voxel_m) {
  check_voxel(voxel_m, "voxel_downsample");
  struct Cell {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t count = 0;
    std::size_t order = 0;
  };
  std::unordered_map<std::uint64_t, Cell> cells;
  cells.reserve(points.size() / 4 + 1);
  for (const auto& p : points) {
    if (!finite(p)) continue;
    auto [it, inserted] = cells.try_emplace(voxel_key(p, voxel_m));
    if (inserted) it->second.order = cells.size() - 1;
    it->second.sum += p;
    ++it->second.count;
  }
  std::vector<Eigen::Vector3d> out(cells.size());
  for (const auto& [k, c] : cells)
    out[c.order] = c.sum / static_cast<double>(c.count);
  return out;
}

std::vector<std::size_t> voxel_representatives(const std::vector<Eigen::Vector3d>& points,
                                               double voxel_m) {
  check_voxel(voxel_m, "voxel_representatives");
  std::unordered_map<std::uint64_t, std::size_t> seen;
  seen.reserve(points.size() / 4 + 1);
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (finite(points[i]) && seen.try_emplace(voxel_key(points[i], voxel_m), i).second)
      keep.push_back(i);
  return keep;
}

}  // namespace rmgs::loop
