// Ray casting against a Scene with Embree. Thread-safe for concurrent casts after
// construction. The scene must outlive the caster.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "sim/scene.hpp"

namespace rmgs::sim {

struct Ray {
  Eigen::Vector3f origin;
  Eigen::Vector3f direction;  // unit length
  float max_range = 1e30f;    // metres
};

struct Hit {
  bool valid = false;
  float distance = 0;  // metres along the ray
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, facing the ray origin
  std::uint32_t triangle = 0;
  std::uint32_t material = 0;
};

class RayCaster {
 public:
  explicit RayCaster(const Scene& scene);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  Hit cast(const Ray& ray) const;
  // Batched (packets of rays); out[i] corresponds to rays[i].
  void cast(const Ray* rays, std::size_t n, Hit* out) const;

  // Albedo (linear RGB [0,1]) and LiDAR reflectivity ([0,1]) at a hit, from its material's
  // procedural texture.
  Eigen::Vector3f albedo(const Hit& hit) const;
  float reflectivity(const Hit& hit) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmgs::sim
