// GCC 12 reports -Warray-bounds inside PCL's GICP templates (Eigen SSE loads of a
// Vector3f, instantiated here); the code is PCL's, not ours. Before every include: the
// warning is attributed to xmmintrin.h, which the first Eigen include brings in.
#pragma GCC diagnostic ignored "-Warray-bounds"

#include "loop/pcl_gicp.hpp"

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>

#include <chrono>
#include <mutex>
#include <stdexcept>
#include <string>

#include "loop/registration_cloud.hpp"

namespace rmgs::loop {
namespace {

// Exposes the iteration count, which PCL keeps protected.
class CountingGicp : public pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
 public:
  int iterations() const { return nr_iterations_; }
};

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const std::vector<Eigen::Vector3d>& points,
                                           const char* what) {
  if (points.size() < 3)
    throw std::invalid_argument(std::string("register_pcl_gicp: ") + what +
                                " needs at least 3 points");
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw std::invalid_argument(std::string("register_pcl_gicp: ") + what + " point " +
                                  std::to_string(i) + " is not finite");
    const Eigen::Vector3f p = points[i].cast<float>();
    (*cloud)[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  return cloud;
}

}  // namespace

GicpResult register_pcl_gicp(const std::vector<Eigen::Vector3d>& source_points,
                             const std::vector<Eigen::Vector3d>& target_points,
                             const core::SE3& initial_T_target_source, const GicpConfig& config,
                             int k_neighbors) {
  config.validate();
  if (k_neighbors < 3) throw std::invalid_argument("register_pcl_gicp: k_neighbors must be >= 3");
  if (!initial_T_target_source.matrix().allFinite())
    throw std::invalid_argument("register_pcl_gicp: the initial guess is not finite");
  static std::once_flag quiet;
  std::call_once(quiet, [] { pcl::console::setVerbosityLevel(pcl::console::L_ERROR); });
  const auto source = to_pcl(source_points, "source");
  const auto target = to_pcl(target_points, "target");

  const auto t0 = std::chrono::steady_clock::now();
  CountingGicp gicp;
  gicp.setMaxCorrespondenceDistance(config.max_correspondence_m);
  gicp.setMaximumIterations(config.max_iterations);
  gicp.setRotationEpsilon(config.rotation_eps_rad);
  gicp.setTransformationEpsilon(config.translation_eps_m);
  gicp.setCorrespondenceRandomness(k_neighbors);
  gicp.setInputSource(source);
  gicp.setInputTarget(target);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  gicp.align(aligned, initial_T_target_source.matrix().cast<float>());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // PCL works in float; the final matrix is re-projected onto SE(3) in double.
  const core::SE3 T = core::SE3::from_matrix(gicp.getFinalTransformation().cast<double>());
  CovarianceOptions cov;
  cov.k_neighbors = k_neighbors;
  const GicpTarget scoring_target(cloud_from_points(target_points, cov));
  GicpResult out =
      evaluate_alignment(cloud_from_points(source_points, cov), scoring_target, T, config);
  out.converged = gicp.hasConverged();
  out.iterations = gicp.iterations();
  out.seconds = seconds;
  return out;
}

}  // namespace rmgs::loop
