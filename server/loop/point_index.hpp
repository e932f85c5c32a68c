// Internal to rmgs_loop (includes PCL, which the library links privately): a k-d tree over
// 3D points for nearest-neighbour queries, safe to query from many threads at once.
#pragma once

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <vector>

namespace rmgs::loop::detail {

class PointIndex {
 public:
  // Coordinates are stored as float (FLANN's type); distances are recomputed in double by
  // the callers where precision matters.
  explicit PointIndex(const std::vector<Eigen::Vector3d>& points);

  // The index of the nearest point and its squared distance (m²) if within
  // max_distance_sq, else -1.
  int nearest(const Eigen::Vector3d& query, double max_distance_sq, float* distance_sq) const;
  // The k nearest points (fewer when the cloud is smaller), nearest first.
  void k_nearest(const Eigen::Vector3d& query, int k, std::vector<int>& indices,
                 std::vector<float>& distances_sq) const;

 private:
  pcl::KdTreeFLANN<pcl::PointXYZ> tree_;
};

}  // namespace rmgs::loop::detail
