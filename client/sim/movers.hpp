// A world that moves (issue 19): pedestrians, cars and parked cars as small analytic solids
// (oriented boxes, vertical cylinders) that follow a sampled track pose(t). The ray caster
// intersects them at each ray's own time (Ray::time_s) alongside the static Embree scene,
// nearest hit wins, so the LiDAR sees a mover where it is at each point's firing time and
// the camera where it is at each row's exposure time: both sensors see one world.
//
// Frames and units: the scene frame S (z up, metres, RayCaster's); times are trajectory
// seconds (0 = the stream start), the clock the rig's poses are computed on. A mover's body
// frame B has x forward (its heading), y left, z up, origin on the ground under its centre.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/procedural_texture.hpp"

namespace rmgs::sim {

struct Hit;
struct Ray;

// One solid of a mover, in its body frame.
struct MoverPart {
  enum Kind : std::uint8_t { kBox, kCylinder } kind = kBox;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();  // box centre; cylinder: axis at its base
  // Box: half extents along B's axes. Cylinder: (radius, radius, height).
  Eigen::Vector3f size = Eigen::Vector3f::Ones();
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};  // linear RGB [0, 1], plain (no texture)
  float reflectivity = 0.3f;                 // LiDAR reflectivity [0, 1]
};

// A sample of a track: the body origin (scene frame) and heading (rad about z from +x).
struct MoverSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0;
  bool present = true;  // false: the mover is not in the world at this sample
};

struct Mover {
  std::uint32_t id = 0;
  std::string kind;  // "pedestrian", "crossing_pedestrian", "car", "parked_car"
  std::vector<MoverPart> parts;
  // samples[k] is the pose at start_s + k · step_s; between samples the pose is linear
  // (the heading along the shorter arc); outside the samples the mover is absent, and
  // between a present and an absent sample too.
  double start_s = 0;
  double step_s = 0.1;
  std::vector<MoverSample> samples;

  // The pose at trajectory time t; false where the mover is absent.
  bool pose(double t, Eigen::Vector3d& position, double& yaw) const;
  // A sphere about the body origin + (0, 0, bound_height) that holds every part, m.
  float bound_radius() const;
  float bound_height() const;
  // Largest speed between two samples, m/s (the cull's sweep over a packet's times).
  double max_speed() const;
};

// The movers of one generated world, ready for ray queries. Thread-safe for concurrent
// queries after construction.
class MovingWorld {
 public:
  explicit MovingWorld(std::vector<Mover> movers);

  const std::vector<Mover>& movers() const { return movers_; }
  bool empty() const { return movers_.empty(); }

  // Where a mover lies along rays[i] at rays[i].time_s nearer than hits[i] (or hits[i] is
  // not valid), hits[i] becomes that hit: Hit::mover = its index in movers(), triangle =
  // the part, u = the body-frame height of the point (m), material 0. Rays with a negative
  // max_range are skipped. Rays are culled in groups of 16: each mover's bounding sphere,
  // swept over the group's times, against the cone of the group's directions from the
  // sphere of its origins, then against each ray; so coherent groups (camera tiles,
  // consecutive LiDAR shots, shadow rays of a tile) are cheap.
  void intersect(const Ray* rays, std::size_t n, Hit* hits) const;
  // True if a mover lies along the ray within (0, max_range] at its time.
  bool occludes(const Ray& ray) const;
  // Batched: sets out[i] = 1 where a mover blocks rays[i] (leaves the others unchanged).
  // Rays with out[i] already set (blocked by the static scene) are not tested again.
  void occludes(const Ray* rays, std::size_t n, std::uint8_t* out) const;
  // Albedo and reflectivity of a mover hit (Hit::mover >= 0): its part's plain material.
  SurfaceSample surface(const Hit& hit) const;

 private:
  struct Bound {
    float radius = 0, height = 0;
    double speed = 0;
    double first_s = 0, last_s = 0;  // the samples' time span
  };
  // Calls visit(j, centre, radius) for each mover j that may meet one of rays[0, m)
  // (m <= 16) by the group cull: its bounding sphere (centre, radius; scene frame, m)
  // swept over the rays' times, in the rays' cone. Stops when visit returns false.
  template <class Visit>
  void visit_near(const Ray* rays, std::size_t m, Visit&& visit) const;

  std::vector<Mover> movers_;
  std::vector<Bound> bounds_;
};

}  // namespace rmgs::sim
