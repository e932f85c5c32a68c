// Ray casting against a Scene with Embree. Thread-safe for concurrent casts after
// construction. The scene must outlive the caster (it is referenced, not copied).
#pragma once

#include <Eigen/Core>
#include <memory>

#include "sim/procedural_texture.hpp"
#include "sim/scene.hpp"

namespace rmgs::sim {

class MovingWorld;  // sim/movers.hpp

struct Ray {
  Eigen::Vector3f origin;     // world frame, metres
  Eigen::Vector3f direction;  // unit length
  float max_range = 1e30f;    // metres
  // Trajectory time (s from the stream start) the ray is cast at: where the movers are
  // (MovingWorld). The static scene does not depend on it.
  double time_s = 0;
};

struct Hit {
  bool valid = false;
  float distance = 0;  // metres along the ray
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, facing the ray origin
  std::uint32_t triangle = 0;
  std::uint32_t material = 0;
  // Barycentric coordinates in the triangle (Embree's): point = (1-u-v) v0 + u v1 + v v2.
  float u = 0, v = 0;
  // Index into the caster's MovingWorld::movers() when a mover was hit (triangle, u and
  // material then mean what MovingWorld::intersect says); -1: the static scene.
  std::int32_t mover = -1;
};

class RayCaster {
 public:
  // Throws std::invalid_argument on an inconsistent scene (index or material out of range)
  // and std::runtime_error when Embree fails. movers (may be null: a static world) are hit
  // along with the scene, at each ray's time; like the scene, referenced and must outlive
  // the caster.
  explicit RayCaster(const Scene& scene, const MovingWorld* movers = nullptr);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  Hit cast(const Ray& ray) const;
  // Batched (packets of 16 rays); out[i] corresponds to rays[i]. Large batches
  // (>= 4096 rays) are split over TBB workers; smaller ones run on the calling thread.
  void cast(const Ray* rays, std::size_t n, Hit* out) const;
  // coherent: consecutive groups of 16 rays are close in origin and direction (camera
  // tiles), letting Embree trace them as packets.
  void cast(const Ray* rays, std::size_t n, Hit* out, bool coherent) const;
  // True if anything lies along the ray within (0, max_range] (shadow rays; cheaper).
  bool occluded(const Ray& ray) const;
  // Batched occlusion on the calling thread (packets of 16): out[i] = 1 if rays[i] is
  // blocked, else 0 (also 0 for a ray with negative max_range).
  void occluded(const Ray* rays, std::size_t n, std::uint8_t* out) const;

  // Albedo (linear RGB [0,1]) and LiDAR reflectivity ([0,1]) at a hit, from its material's
  // procedural texture.
  Eigen::Vector3f albedo(const Hit& hit) const;
  float reflectivity(const Hit& hit) const;
  // Both at once; footprint = surface size of one pixel in metres (0 = full detail).
  SurfaceSample surface(const Hit& hit, float footprint = 0.0f) const;

  const Scene& scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmgs::sim
