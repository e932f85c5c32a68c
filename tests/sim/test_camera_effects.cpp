// The camera's realism effects (camera_effects.hpp), each measured on a rendered image: a
// rolling-shutter row is exposed at its own time, motion blur widens an edge by its image
// motion over the exposure, vignetting darkens the corners by the requested fraction, the
// auto-exposure gain moves in whole steps, the JPEG quality trades size for error, the sky
// gain saturates the sky and nothing else; neutral effects leave the ideal bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "sim/camera_model.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/presets.hpp"

namespace rmgs::sim {
namespace {

using Eigen::Vector3d;

// A walk around small_loop; the camera is the preset's (640 × 512, 10 Hz).
struct Rig {
  SimPreset preset = make_preset("small_loop");
  Trajectory trajectory{preset.trajectory};

  core::SE3 T_world_camera(double t) const {
    return trajectory.pose_scene(t) * preset.T_imu_camera;
  }
  // The cruise time of the fastest yaw: the rolling shutter and the blur are largest.
  double fastest_turn() const {
    double best_t = 0, best = 0;
    for (double t = 6; t < preset.duration_s - 1; t += 0.05) {
      const double w = std::abs(trajectory.state(t).angular_velocity.z());
      if (w > best) best = w, best_t = t;
    }
    return best_t;
  }
};

// Flat lighting (radiance = albedo · ambient), no sky, no exposure drift: a white surface
// is one uniform level, the background black.
CameraParams flat_camera(const SimPreset& preset, float ambient) {
  CameraParams p = preset.camera;
  p.exposure_amplitude = 0;
  p.shading.sky_brightness = 0;
  p.shading.ambient = ambient;
  p.shading.sun_intensity = 0;
  p.shading.shadows = false;
  return p;
}

// albedo 1 everywhere (the texture's variation is clipped away at base 5).
std::uint32_t white(Scene& scene) {
  Material m;
  m.kind = SurfaceKind::kClutter;
  m.base_rgb = Eigen::Vector3f::Constant(5.0f);
  return scene.add_material(m);
}

// A vertical white plate `depth` m ahead of the camera at T_wc, its left edge on the optical
// axis (the plate fills the image's right half), facing the camera.
struct EdgePlate {
  Vector3d edge, ahead, right;  // a point of the edge; horizontal unit axes
  EdgePlate(const core::SE3& T_wc, double depth, Scene& scene) {
    const Eigen::Matrix3d R = T_wc.rotation().matrix();
    ahead = Vector3d(R(0, 2), R(1, 2), 0).normalized();
    right = Vector3d(R(0, 0), R(1, 0), 0).normalized();
    edge = T_wc.translation() + depth * ahead;
    const Vector3d c = edge + 3.0 * right;
    scene.add_box({c.x(), c.y(), edge.z() - 5}, {0.01, 6.0, 10.0}, std::atan2(ahead.y(), ahead.x()),
                  white(scene));
  }
  // The (sub-pixel) column where row `row` of a camera at T_wc sees the edge.
  double column(const CameraRenderer& cam, const core::SE3& T_wc, int row) const {
    double lo = 0, hi = cam.intrinsics().width - 1.0;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      Vector3d ray;
      EXPECT_TRUE(cam.unproject({mid, double(row)}, ray));
      const Vector3d d = T_wc.rotation() * ray, o = T_wc.translation();
      const double s = (edge - o).dot(ahead) / d.dot(ahead);  // to the plate's plane
      ((o + s * d - edge).dot(right) > 0 ? hi : lo) = mid;
    }
    return 0.5 * (lo + hi);
  }
};

// The first plate column of `row` (the plate is right of the edge) minus half a pixel: a
// pixel is white when its centre is right of the edge.
double first_lit_column(const cv::Mat& rgb, int row) {
  for (int col = 0; col < rgb.cols; ++col)
    if (rgb.at<cv::Vec3b>(row, col)[1] > 0) return col - 0.5;
  return -1;
}

double to_linear(std::uint8_t v) {
  const double s = v / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

// The edge plate 6 m ahead of the camera in small_loop's fastest turn, flat lit.
struct TurningEdge {
  Rig rig;
  double t = rig.fastest_turn();
  Scene scene;
  EdgePlate plate{rig.T_world_camera(t), 6.0, scene};
  RayCaster caster{scene};
  CameraParams params = flat_camera(rig.preset, 0.5f);
  CameraRenderer cam{caster, params.intrinsics};

  // The image at t with `effects`; *sub_exposures: the motion blur's renders.
  cv::Mat develop(const CameraEffects& effects, int* sub_exposures = nullptr) {
    CameraParams p = params;
    p.effects = effects;
    CameraModel camera(caster, p, rig.preset.T_imu_camera);
    cv::Mat image = camera.develop(rig.trajectory, t);
    if (sub_exposures) *sub_exposures = camera.sub_exposures();
    return image;
  }
  // Where `row` sees the edge from the camera pose at `time`.
  double column(int row, double time) const {
    return plate.column(cam, rig.T_world_camera(time), row);
  }
};

TEST(CameraEffects, RollingShutterRowIsExposedAtItsOwnTime) {
  TurningEdge edge;
  const double t = edge.t;
  CameraEffects rolling, global;
  rolling.rolling_shutter_readout_ms = 30;
  global.sky_gain = 1;  // neutral: the effects path with a global shutter
  const cv::Mat rs = edge.develop(rolling), gs = edge.develop(global);
  const int H = rs.rows;
  double worst_rs = 0, worst_gs = 0, last_shift = 0;
  std::vector<double> rows, shifts;
  for (int row = 0; row < H; row += 8) {
    const double at_row = edge.column(row, t + 0.030 * row / H);
    const double at_stamp = edge.column(row, t);
    worst_rs = std::max(worst_rs, std::abs(first_lit_column(rs, row) - at_row));
    worst_gs = std::max(worst_gs, std::abs(first_lit_column(gs, row) - at_stamp));
    rows.push_back(row);
    shifts.push_back(first_lit_column(rs, row) - first_lit_column(gs, row));
    last_shift = at_row - at_stamp;
  }
  EXPECT_LT(worst_rs, 0.6) << "each row is seen from the pose at its own time";
  EXPECT_LT(worst_gs, 0.6) << "readout 0: every row from the stamp's pose";
  // The turn moves the edge by several pixels over the readout, linearly in the row.
  ASSERT_GT(std::abs(last_shift), 4.0) << "the test needs a visible shift";
  cv::Vec4f line;
  std::vector<cv::Point2f> pts;
  for (std::size_t i = 0; i < rows.size(); ++i)
    pts.emplace_back(float(rows[i]), float(shifts[i]));
  cv::fitLine(pts, line, cv::DIST_L2, 0, 0.01, 0.01);
  const double slope = line[1] / line[0];
  EXPECT_NEAR(slope * (H - 8), last_shift, 0.1 * std::abs(last_shift) + 0.5);
  double residual = 0;
  for (const auto& p : pts)
    residual = std::max(residual, std::abs(line[3] + slope * (p.x - line[2]) - p.y));
  EXPECT_LT(residual, 1.1);
}

// Edge width √12 · σ of the edge profile's derivative (a ramp of width w: w), averaged over
// the middle rows, in linear radiance normalized to the plate's level.
double edge_width(const cv::Mat& rgb, double plate_level) {
  double sum = 0;
  int n = 0;
  for (int row = 150; row < 360; row += 3, ++n) {
    double m0 = 0, m1 = 0, m2 = 0, prev = 0;
    for (int col = 0; col < rgb.cols; ++col) {
      const double v = to_linear(rgb.at<cv::Vec3b>(row, col)[1]) / plate_level;
      const double d = v - prev;
      prev = v;
      m0 += d, m1 += d * col, m2 += d * col * col;
    }
    sum += std::sqrt(12 * std::max(0.0, m2 / m0 - (m1 / m0) * (m1 / m0)));
  }
  return sum / n;
}

TEST(CameraEffects, MotionBlurWidensAnEdgeBySpeedTimesExposure) {
  TurningEdge edge;
  CameraEffects sharp, blurred;
  sharp.sky_gain = 1;
  blurred.exposure_time_ms = 30;
  int n_sharp = 0, n_blurred = 0;
  const cv::Mat a = edge.develop(sharp, &n_sharp), b = edge.develop(blurred, &n_blurred);
  EXPECT_EQ(n_sharp, 1);
  // The edge's image speed at the middle row, px/s, times the exposure.
  const double dt = 1e-3;
  const double speed = (edge.column(256, edge.t + dt) - edge.column(256, edge.t - dt)) / (2 * dt);
  const double motion = std::abs(speed) * 0.030;
  ASSERT_GT(motion, 3.0) << "the test needs a visible blur";
  EXPECT_EQ(n_blurred, std::min(kMaxSubExposures, int(std::ceil(motion))));
  const double level = to_linear(a.at<cv::Vec3b>(256, 600)[1]);
  EXPECT_LT(edge_width(a, level), 0.3);
  EXPECT_NEAR(edge_width(b, level), motion, 0.15 * motion + 0.3);
  // Centred on the stamp: the blurred edge's middle is where the sharp edge is.
  const auto middle = [&](const cv::Mat& img) {
    double lit = 0;
    for (int col = 0; col < img.cols; ++col)
      lit += to_linear(img.at<cv::Vec3b>(256, col)[1]) / level;
    return img.cols - lit;  // columns left of the edge
  };
  EXPECT_NEAR(middle(b), middle(a), 0.75);
}

TEST(CameraEffects, MotionBlurSubExposuresAreBounded) {
  EXPECT_EQ(motion_blur_sub_exposures(0.0), 1);
  EXPECT_EQ(motion_blur_sub_exposures(0.9), 1);
  EXPECT_EQ(motion_blur_sub_exposures(2.5), 3);
  EXPECT_EQ(motion_blur_sub_exposures(100.0), kMaxSubExposures);
}

// A white wall 4 m ahead filling the view (the camera at rest at t = 0).
struct Wall {
  Rig rig;
  Scene scene;
  Wall() {
    const core::SE3 T = rig.T_world_camera(0);
    Scene unused;
    const EdgePlate probe(T, 4.0, unused);  // for its axes; the wall covers the whole view
    const Vector3d c = probe.edge;
    scene.add_box({c.x(), c.y(), c.z() - 20}, {0.01, 60.0, 40.0},
                  std::atan2(probe.ahead.y(), probe.ahead.x()), white(scene));
  }
};

TEST(CameraEffects, VignettingDarkensTheCornersByTheFalloff) {
  const Wall wall;
  const RayCaster caster(wall.scene);
  CameraParams params = flat_camera(wall.rig.preset, 0.5f);
  params.effects.sky_gain = 1;
  CameraModel plain(caster, params, wall.rig.preset.T_imu_camera);
  params.effects.vignetting_corner_falloff = 0.3;
  CameraModel vignetted(caster, params, wall.rig.preset.T_imu_camera);
  const cv::Mat a = plain.develop(wall.rig.trajectory, 0);
  const cv::Mat b = vignetted.develop(wall.rig.trajectory, 0);
  const auto ratio = [&](int col, int row) {
    return to_linear(b.at<cv::Vec3b>(row, col)[1]) / to_linear(a.at<cv::Vec3b>(row, col)[1]);
  };
  const auto& K = params.intrinsics;
  const int cx = int(std::lround(K.cx)), cy = int(std::lround(K.cy));
  EXPECT_NEAR(ratio(cx, cy), 1.0, 0.02) << "the centre keeps its brightness";
  // (cx, cy) is left of and above the centre: the bottom-right corner is the farthest.
  EXPECT_NEAR(ratio(K.width - 1, K.height - 1), 0.7, 0.02);
  const cv::Mat f = vignetting_factors(K, 0.3);
  for (const auto& [col, row] : std::vector<std::pair<int, int>>{{0, 0}, {100, 400}, {500, 60}}) {
    EXPECT_NEAR(ratio(col, row), f.at<float>(row, col), 0.02) << col << "," << row;
    EXPECT_LT(f.at<float>(row, col), 0.99);
  }
  EXPECT_GT(ratio(0, 0), 0.7) << "a nearer corner loses less";
}

TEST(CameraEffects, AutoExposureGainMovesInWholeSteps) {
  AutoExposure ae(0.5);
  EXPECT_EQ(ae.update(0.2), 0.0);  // the first frame is the reference
  std::vector<double> gains;
  for (int i = 1; i <= 40; ++i)  // the scene darkens by 6 dB over 20 frames, then holds
    gains.push_back(ae.update(0.2 * std::pow(10.0, -6.0 / 20 * std::min(i, 20) / 20.0)));
  double prev = 0;
  for (double g : gains) {
    EXPECT_NEAR(std::remainder(g, 0.5), 0.0, 1e-12) << g;
    EXPECT_LE(std::abs(g - prev), 0.5 + 1e-12) << "at most one step a frame";
    prev = g;
  }
  EXPECT_NEAR(gains.back(), 6.0, 0.75 * 0.5) << "it follows the scene";
  EXPECT_EQ(gains[38], gains[39]) << "and settles";
}

TEST(CameraEffects, AutoExposureAppliesItsGainToTheImage) {
  const Wall wall;
  const RayCaster caster(wall.scene);
  CameraParams params = flat_camera(wall.rig.preset, 0.2f);
  params.exposure_amplitude = 0.3;  // the scene brightness the controller follows
  params.exposure_period_s = 3;
  params.effects.auto_exposure_step_db = 1.0;
  CameraModel camera(caster, params, wall.rig.preset.T_imu_camera);
  int changes = 0;
  double prev = 0;
  for (int i = 0; i < 15; ++i) {
    const double t = 0.1 * i;  // at rest: only the exposure drift changes the scene
    const cv::Mat img = camera.develop(wall.rig.trajectory, t);
    const double g = camera.gain_db();
    EXPECT_NEAR(std::remainder(g, 1.0), 0.0, 1e-12);
    if (g != prev) {
      ++changes;
      EXPECT_NEAR(std::abs(g - prev), 1.0, 1e-12);
    }
    prev = g;
    const double want = 0.2 * camera.exposure(t) * std::pow(10.0, g / 20);
    EXPECT_NEAR(to_linear(img.at<cv::Vec3b>(256, 313)[1]) / want, 1.0, 0.03) << i;
  }
  EXPECT_GE(changes, 2);
}

TEST(CameraEffects, JpegQualityTradesSizeForError) {
  const SimPreset preset = make_preset("small_loop");
  const Trajectory traj(preset.trajectory);
  SimPreset p = preset;
  p.layout = preset_layout(p, traj);
  const Scene scene = build_campus(p.layout);
  const RayCaster caster(scene);
  CameraParams params = preset.camera;
  const sensors::CameraImage ideal =
      CameraModel(caster, params, preset.T_imu_camera).capture(traj, 0, 60);
  params.effects.jpeg_quality = params.jpeg_quality;  // the preset's quality: the same bytes
  EXPECT_EQ(CameraModel(caster, params, preset.T_imu_camera).capture(traj, 0, 60).data, ideal.data);
  CameraModel reference(caster, preset.camera, preset.T_imu_camera);
  const cv::Mat sharp = reference.develop(traj, 6.0);
  cv::Mat sharp_bgr;
  cv::cvtColor(sharp, sharp_bgr, cv::COLOR_RGB2BGR);
  std::size_t prev_size = 0;
  double prev_error = 1e9;
  for (const int q : {20, 50, 80, 95}) {
    params.effects.jpeg_quality = q;
    const sensors::CameraImage img =
        CameraModel(caster, params, preset.T_imu_camera).capture(traj, 0, 60);
    const cv::Mat decoded = cv::imdecode(img.data, cv::IMREAD_COLOR);
    const double error =
        cv::norm(decoded, sharp_bgr, cv::NORM_L2) / std::sqrt(double(sharp.total()));
    EXPECT_GT(img.data.size(), prev_size) << q;
    EXPECT_LT(error, prev_error) << q;
    prev_size = img.data.size();
    prev_error = error;
  }
}

TEST(CameraEffects, SkyGainSaturatesTheSkyNotTheGround) {
  const Rig rig;
  Scene scene;
  Material ground;
  const std::uint32_t g = scene.add_material(ground);  // grass noise
  scene.add_quad({-500, -500, 0}, {500, -500, 0}, {500, 500, 0}, {-500, 500, 0}, {-500, -500},
                 {500, -500}, {500, 500}, {-500, 500}, g);
  const RayCaster caster(scene);
  CameraParams params = rig.preset.camera;
  params.exposure_amplitude = 0;
  CameraModel plain(caster, params, rig.preset.T_imu_camera);  // the ideal camera
  params.effects.sky_gain = 4;  // the zenith's red (0.22) clips too at 4
  CameraModel bright(caster, params, rig.preset.T_imu_camera);
  const cv::Mat a = plain.develop(rig.trajectory, 0), b = bright.develop(rig.trajectory, 0);
  const CameraRenderer cam(caster, params.intrinsics);
  const core::SE3 T = rig.T_world_camera(0);
  int sky = 0, ground_px = 0, saturated_before = 0;
  for (int row = 0; row < a.rows; row += 4) {
    for (int col = 0; col < a.cols; col += 4) {
      const bool up = (T.rotation() * cam.pixel_ray(col, row).cast<double>()).z() > 0.02;
      const bool down = (T.rotation() * cam.pixel_ray(col, row).cast<double>()).z() < -0.02;
      if (up) {
        ++sky;
        EXPECT_EQ(b.at<cv::Vec3b>(row, col), cv::Vec3b(255, 255, 255)) << col << "," << row;
        saturated_before += a.at<cv::Vec3b>(row, col) == cv::Vec3b(255, 255, 255);
      } else if (down) {
        ++ground_px;
        EXPECT_EQ(b.at<cv::Vec3b>(row, col), a.at<cv::Vec3b>(row, col)) << col << "," << row;
      }
    }
  }
  EXPECT_GT(sky, 1000);
  EXPECT_GT(ground_px, 1000);
  EXPECT_EQ(saturated_before, 0) << "gain 1: the sky is not clipped";
}

TEST(CameraEffects, LinearRenderToneMapsToTheIdealBytes) {
  const Wall wall;
  const RayCaster caster(wall.scene);
  const CameraRenderer cam(caster, wall.rig.preset.camera.intrinsics);
  const core::SE3 T = wall.rig.T_world_camera(0) * core::SE3(core::SO3::exp({0.3, 0.2, 0}), {});
  const ShadingParams shading = wall.rig.preset.camera.shading;
  const cv::Mat a = cam.render(T, shading);
  const cv::Mat b = CameraRenderer::tone_map(cam.render_linear({T}, shading));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_THROW(cam.render_linear({T, T}, shading), std::invalid_argument);
}

TEST(CameraEffects, OutOfRangeEffectsAreInputErrors) {
  const auto bad = [](auto set) {
    CameraEffects e;
    set(e);
    EXPECT_THROW(validate_camera_effects(e, 0.1), core::InputError);
  };
  bad([](CameraEffects& e) { e.rolling_shutter_readout_ms = 150; });
  bad([](CameraEffects& e) { e.exposure_time_ms = -1; });
  bad([](CameraEffects& e) { e.vignetting_corner_falloff = 1; });
  bad([](CameraEffects& e) { e.jpeg_quality = 80.5; });
  bad([](CameraEffects& e) { e.jpeg_quality = 101; });
  bad([](CameraEffects& e) { e.sky_gain = NAN; });
  bad([](CameraEffects& e) { e.auto_exposure_step_db = 30; });
  EXPECT_NO_THROW(validate_camera_effects(realism_profile("harsh").camera, 0.1));
}

// The rig's sensors.yaml says the camera is rolling shutter, with its readout, only when
// the effect is on.
TEST(CameraEffects, SensorsYamlCarriesTheReadoutOnlyWhenOn) {
  const SimPreset preset = make_preset("small_loop");
  EXPECT_EQ(make_sensor_config(preset, true).camera_rolling_shutter_readout_ns, 0);
  GeneratorOptions options;
  options.realism = only_effects(realism_profile("typical"), {"camera_rolling_shutter"});
  const SimPreset rolling = apply_overrides(preset, options);
  EXPECT_EQ(make_sensor_config(rolling, true).camera_rolling_shutter_readout_ns, 30'000'000);
  EXPECT_NE(sensors::sensor_config_to_yaml(make_sensor_config(rolling, true))
                .find("rolling_shutter_readout_ns: 30000000"),
            std::string::npos);
}

}  // namespace
}  // namespace rmgs::sim
