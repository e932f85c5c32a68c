#include "loop/point_index.hpp"

#include <algorithm>

namespace rmgs::loop::detail {

PointIndex::PointIndex(const std::vector<Eigen::Vector3d>& points) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f p = points[i].cast<float>();
    (*cloud)[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  // Exact search (eps 0), unsorted results are not needed: keep FLANN's defaults.
  tree_.setInputCloud(cloud);
}

int PointIndex::nearest(const Eigen::Vector3d& query, double max_distance_sq,
                        float* distance_sq) const {
  const Eigen::Vector3f q = query.cast<float>();
  // One small buffer per thread: this is called once per source point and iteration.
  thread_local std::vector<int> idx(1);
  thread_local std::vector<float> d2(1);
  if (tree_.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, idx, d2) < 1) return -1;
  if (static_cast<double>(d2[0]) > max_distance_sq) return -1;
  if (distance_sq) *distance_sq = d2[0];
  return idx[0];
}

void PointIndex::k_nearest(const Eigen::Vector3d& query, int k, std::vector<int>& indices,
                           std::vector<float>& distances_sq) const {
  const Eigen::Vector3f q = query.cast<float>();
  indices.resize(static_cast<std::size_t>(k));
  distances_sq.resize(static_cast<std::size_t>(k));
  const int found =
      tree_.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), k, indices, distances_sq);
  indices.resize(static_cast<std::size_t>(std::max(found, 0)));
  distances_sq.resize(indices.size());
}

}  // namespace rmgs::loop::detail
