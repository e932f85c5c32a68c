// A procedural outdoor campus as a triangle mesh with procedural surface textures.
// World frame: z up, metres. The layout is built around a closed road centreline so the
// trajectory (which follows the road) never passes through geometry.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace rmgs::sim {

class Terrain;

// A procedural texture; albedo is a deterministic function of (material, surface point).
enum class SurfaceKind : std::uint8_t {
  kGround,    // grass / gravel noise
  kRoad,      // asphalt noise with painted lane markings
  kFacade,    // brick / panels with windows
  kPole,      // painted metal
  kClutter,   // boxes, benches, bins, parked cars
  kTree,      // foliage
  kInterior,  // indoor surfaces: tiled walls with posters, floor tiles, ceiling panels
};

struct Material {
  SurfaceKind kind = SurfaceKind::kGround;
  Eigen::Vector3f base_rgb{0.5f, 0.5f, 0.5f};  // linear [0,1]
  float reflectivity = 0.5f;                   // LiDAR reflectivity in [0,1]
  std::uint32_t pattern_seed = 0;  // selects the pattern variant (style = seed % styles)
  float road_half_width = 4.0f;    // kRoad only: lateral offset (m) of the road edges
};

// A straight, closed-ceiling corridor (scene frame). Walls, floor and ceiling are flat:
// inside it, LiDAR point-to-plane constraints along the axis vanish, while the interior
// texture keeps the camera image rich. Both ends are open.
struct CorridorSpec {
  Eigen::Vector2d start{0, 0}, end{30, 0};  // ends of the axis (x, y), metres
  double width = 3.0;                       // between the inner wall faces, m
  double height = 3.0;                      // from the floor to the ceiling, m
  double wall_thickness = 0.3;              // walls and ceiling slab, m
  // Along the axis beyond each end nothing is placed for this many metres (within the
  // view cone through the opening), so from inside the LiDAR sees no vertical surfaces
  // through the far opening.
  double clear_view_m = 0.0;
};

// A street of identical buildings (the `facades` preset): instead of the random campus,
// the same building (geometry and facade texture) every `bay_m` metres of road on both
// sides, the same lamp post in front of each, on untextured ground and an asphalt strip
// that is uniform along the road, so one bay looks like the next to the LiDAR and camera.
struct FacadeStreetSpec {
  double bay_m = 0.0;          // nominal building pitch along the road; 0 = the ordinary campus
  double width_m = 7.0;        // building width along the road (< bay_m: a gap between)
  double depth_m = 6.0;        // building depth away from the road
  double height_m = 10.0;      // m
  double setback_m = 2.0;      // from the road edge to the facades
  double lamp_offset_m = 0.6;  // lamp posts this far outside the road edge
};

// The pitch the street uses: bay_m stretched or shrunk so that a whole number of bays fills
// the closed road (no seam where the first bay meets the last).
double facade_bay_pitch(const FacadeStreetSpec& spec, double road_length);

struct CampusLayout {
  // Closed road centreline (x, y) in metres; the last point connects to the first.
  std::vector<Eigen::Vector2d> road_centerline;
  double road_half_width = 4.0;   // metres
  double building_setback = 3.0;  // metres from the road edge to the nearest facade
  double extent_margin = 40.0;    // objects populate this far beyond the road's bounding box;
                                  // the bare ground plane runs on 1 km further (horizon)
  std::uint64_t seed = 1;
  // Corridors along the road (the road passes through them); objects keep off them.
  std::vector<CorridorSpec> corridors;
  FacadeStreetSpec facade_street;  // bay_m > 0: identical facades instead of the campus
  // A sloped campus: the whole scene is sheared by z += slope · (x, y), so the ground is the
  // plane through the origin (the road's first point) with this gradient (dz/dx, dz/dy);
  // walls stay vertical, roofs and road follow the ground. Zero: the level campus, built
  // exactly as without it. |slope| <= 0.15 per axis.
  Eigen::Vector2d ground_slope = Eigen::Vector2d::Zero();
  // Hills, kerbs and speed humps (terrain.hpp; null: the flat campus): the ground becomes a
  // grid that follows the hills, the kerbs a pavement kPavementWidth wide, humps lie across
  // the road, and every object is moved onto the ground under it (campus_terrain.cpp). Not with
  // corridors, the facade street or a ground slope.
  std::shared_ptr<const Terrain> terrain;
};

// The ground plane is z = 0 (z = ground_slope · (x, y) when sloped); the road surface lies
// this far above it (no z-fighting).
inline constexpr float kRoadSurfaceHeight = 0.02f;  // metres

struct Scene {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;        // indices into vertices, counter-clockwise
  std::vector<std::uint32_t> triangle_material;  // index into materials per triangle
  std::vector<Material> materials;
  CampusLayout layout;
  // Texture coordinates (metres) per vertex, parallel to `vertices`; the procedural
  // textures are functions of them. Road: (arc length, lateral offset, + left); side faces:
  // (along the face, z); horizontal faces and ground: (x, y); cylinders: (arc, axial).
  // When its size differs from vertices (hand-made meshes), textures use world (x, y).
  std::vector<Eigen::Vector2f> uvs;

  // Adds an axis-aligned box rotated by `yaw` about z, bottom face at z = base_z.
  // center_xy_base = (center x, center y, base z); size = (along yawed x, yawed y, z).
  void add_box(const Eigen::Vector3d& center_xy_base, const Eigen::Vector3d& size, double yaw,
               std::uint32_t material);

  // Returns the new material's index.
  std::uint32_t add_material(const Material& m);
  void add_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    const Eigen::Vector2f& uv_a, const Eigen::Vector2f& uv_b,
                    const Eigen::Vector2f& uv_c, std::uint32_t material);
  // Quad a-b-c-d (counter-clockwise seen from the front) as two triangles.
  void add_quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d, const Eigen::Vector2f& uv_a, const Eigen::Vector2f& uv_b,
                const Eigen::Vector2f& uv_c, const Eigen::Vector2f& uv_d, std::uint32_t material);
  // Closed prism with `sides` faces approximating a cylinder of `radius` from p0 to p1.
  void add_cylinder(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, int sides,
                    std::uint32_t material);
  // Upright closed cone: base disc at base_center, apex `height` above it.
  void add_cone(const Eigen::Vector3d& base_center, double radius, double height, int sides,
                std::uint32_t material);

  std::size_t triangle_count() const { return triangles.size(); }
};

// A closed polyline in the (x, y) plane, parametrized by arc length s in [0, length()).
class RoadCenterline {
 public:
  struct Sample {
    Eigen::Vector2d point;
    Eigen::Vector2d tangent;  // unit, direction of increasing s
    Eigen::Vector2d left;     // unit, tangent rotated +90° about z
  };

  // Throws std::invalid_argument with fewer than 3 distinct points.
  explicit RoadCenterline(const std::vector<Eigen::Vector2d>& points);

  double length() const { return cumulative_.back(); }
  // Wraps s into [0, length()).
  Sample at(double s) const;
  // Horizontal distance (metres) from p to the polyline.
  double distance(const Eigen::Vector2d& p) const;
  const std::vector<Eigen::Vector2d>& points() const { return points_; }
  // Arc length at points()[i]; one more entry than points: the last is length().
  const std::vector<double>& cumulative() const { return cumulative_; }

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> cumulative_;
};

// A closed rounded-rectangle centreline centred at `center`, counter-clockwise, sampled
// every `spacing` metres (corners as circular arcs of `corner_radius`).
std::vector<Eigen::Vector2d> rounded_rectangle_centerline(double size_x, double size_y,
                                                          double corner_radius, double spacing,
                                                          const Eigen::Vector2d& center = {0, 0});

// Deterministic for a given layout (including its seed). Throws std::invalid_argument on a
// centreline with fewer than 3 points or a non-positive road half-width. With
// layout.facade_street.bay_m > 0 the scene is the street of identical facades instead
// (facade_street.cpp; corridors are not supported there).
Scene build_campus(const CampusLayout& layout);

}  // namespace rmgs::sim
