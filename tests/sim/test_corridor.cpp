// The corridor preset: geometrically degenerate along its axis for the LiDAR, strongly
// textured for the camera, walked through along its axis.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "sim/camera_renderer.hpp"
#include "sim/livox_pattern.hpp"
#include "sim/presets.hpp"
#include "sim/ray_caster.hpp"

namespace rmgs::sim {
namespace {

// The corridor preset's trajectory, scene and ray caster, built once.
struct CorridorWorld {
  SimPreset preset = make_preset("corridor");
  Trajectory trajectory{preset.trajectory};
  Scene scene;
  std::unique_ptr<RayCaster> caster;
  CorridorSpec corridor;  // scene frame
  std::vector<std::pair<double, double>> passages;
  CorridorWorld() {
    const CampusLayout layout = preset_layout(preset, trajectory);
    scene = build_campus(layout);
    caster = std::make_unique<RayCaster>(scene);
    corridor = layout.corridors.at(0);
    passages = corridor_passages(corridor, trajectory, preset.duration_s);
  }
  Eigen::Vector3d axis() const {
    const Eigen::Vector2d a = (corridor.end - corridor.start).normalized();
    return {a.x(), a.y(), 0.0};
  }
  double mid_passage() const { return 0.5 * (passages.at(0).first + passages.at(0).second); }
};

const CorridorWorld& world() {
  static const CorridorWorld w;
  return w;
}

struct NormalStats {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();  // mean of n nᵀ over the hits
  double interior_fraction = 0;                       // hits on corridor surfaces
  double vertical_outside = 0;  // fraction of hits on other, not horizontal, surfaces
  std::size_t hits = 0;
};

// One scan's worth of Avia pattern rays from the LiDAR pose at time t.
NormalStats lidar_normals(const CorridorWorld& w, double t) {
  const core::SE3 T = w.trajectory.pose_scene(t) * w.preset.T_imu_lidar;
  const LivoxPattern pattern(w.preset.lidar.pattern);
  const int n =
      static_cast<int>(w.preset.lidar.pattern.point_rate_hz / w.preset.lidar.scan_rate_hz);
  std::vector<Ray> rays(n);
  for (int i = 0; i < n; ++i) {
    rays[i].origin = T.translation().cast<float>();
    rays[i].direction = (T.rotation() * pattern.direction(i)).normalized().cast<float>();
    rays[i].max_range = 450.0f;
  }
  std::vector<Hit> hits(n);
  w.caster->cast(rays.data(), rays.size(), hits.data());
  NormalStats s;
  std::size_t interior = 0, vertical_outside = 0;
  for (const Hit& h : hits) {
    if (!h.valid) continue;
    const Eigen::Vector3d nrm = h.normal.cast<double>();
    s.scatter += nrm * nrm.transpose();
    ++s.hits;
    const bool inner = w.scene.materials[h.material].kind == SurfaceKind::kInterior;
    interior += inner;
    vertical_outside += !inner && std::abs(nrm.z()) < 0.99;
  }
  const double count = static_cast<double>(std::max<std::size_t>(s.hits, 1));
  s.scatter /= count;
  s.interior_fraction = static_cast<double>(interior) / count;
  s.vertical_outside = static_cast<double>(vertical_outside) / count;
  return s;
}

TEST(CorridorPreset, IsListedAndOnlyItHasACorridor) {
  const auto names = preset_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "corridor"), names.end());
  for (const auto& name : names)
    EXPECT_EQ(make_preset(name).corridors.empty(), name != "corridor") << name;
}

TEST(CorridorPreset, WalksOnceThroughAlongTheAxisAtWalkingSpeed) {
  const CorridorWorld& w = world();
  EXPECT_GE(w.preset.duration_s, 40.0);
  EXPECT_LE(w.preset.duration_s, 60.0);
  EXPECT_GE(w.trajectory.cruise_speed(), 1.2);
  EXPECT_LE(w.trajectory.cruise_speed(), 1.55);
  const double length = (w.corridor.end - w.corridor.start).norm();
  EXPECT_GE(length, 30.0);
  ASSERT_EQ(w.passages.size(), 1u);
  const auto [enter, leave] = w.passages[0];
  EXPECT_NEAR(leave - enter, length / w.trajectory.cruise_speed(), 0.3);
  EXPECT_GT(enter, 10.0);                        // constrained campus before ...
  EXPECT_LT(leave, w.preset.duration_s - 10.0);  // ... and after
  // Along the axis: near the centre line, heading along it.
  const Eigen::Vector2d a = (w.corridor.end - w.corridor.start).normalized();
  for (double t = enter; t <= leave; t += 0.5) {
    const core::SE3 T = w.trajectory.pose_scene(t);
    const Eigen::Vector2d q = T.translation().head<2>() - w.corridor.start;
    EXPECT_LT(std::abs(q.x() * a.y() - q.y() * a.x()), 0.2) << "t = " << t;
    const Eigen::Vector3d forward = T.rotation().matrix().col(0);
    EXPECT_GT(forward.head<2>().normalized().dot(a), std::cos(3.0 * M_PI / 180)) << "t = " << t;
  }
}

TEST(CorridorPreset, LidarGeometryIsDegenerateAlongTheAxisInside) {
  const CorridorWorld& w = world();
  const NormalStats inside = lidar_normals(w, w.mid_passage());
  ASSERT_GT(inside.hits, 20000u);
  // Corridor surfaces, and through the far opening only the level ground beyond it.
  EXPECT_GT(inside.interior_fraction, 0.9);
  EXPECT_EQ(inside.vertical_outside, 0.0);
  const Eigen::Vector3d a = w.axis();
  // No normal has a component along the axis, while the other two directions are well
  // constrained (walls: lateral; floor and ceiling: vertical).
  EXPECT_LT(a.dot(inside.scatter * a), 1e-3);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inside.scatter);
  EXPECT_LT(eig.eigenvalues()(0), 1e-3);
  EXPECT_GT(std::abs(eig.eigenvectors().col(0).dot(a)), 0.99);
  EXPECT_GT(eig.eigenvalues()(1), 0.1);
  // Out in the campus at the start the same measure is far from degenerate.
  const NormalStats outside = lidar_normals(w, 3.0);
  EXPECT_GT(a.dot(outside.scatter * a), 0.02);
}

TEST(CorridorPreset, CameraSeesTextureInside) {
  const CorridorWorld& w = world();
  const CameraRenderer renderer(*w.caster, w.preset.camera.intrinsics);
  for (const double f : {0.25, 0.5, 0.75}) {
    const auto [enter, leave] = w.passages.at(0);
    const double t = enter + f * (leave - enter);
    const cv::Mat rgb = renderer.render(w.trajectory.pose_scene(t) * w.preset.T_imu_camera,
                                        w.preset.camera.shading);
    cv::Mat gray, blurred, detail;
    cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
    gray.convertTo(gray, CV_32F);
    cv::GaussianBlur(gray, blurred, cv::Size(0, 0), 2.0);
    detail = gray - blurred;  // fine texture, not the brightness falloff down the corridor
    cv::Scalar mean, stddev, dmean, dstd;
    cv::meanStdDev(gray, mean, stddev);
    cv::meanStdDev(detail, dmean, dstd);
    EXPECT_GT(stddev[0], 15.0) << "t = " << t;
    EXPECT_GT(dstd[0], 6.0) << "t = " << t;
    EXPECT_GT(mean[0], 40.0) << "t = " << t;
    EXPECT_LT(mean[0], 200.0) << "t = " << t;
    const double saturated = cv::countNonZero(gray > 250.0f) / static_cast<double>(gray.total());
    EXPECT_LT(saturated, 0.05) << "t = " << t;
  }
}

}  // namespace
}  // namespace rmgs::sim
