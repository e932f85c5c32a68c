#include "sim/camera_renderer.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace rmgs::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

// Plumb-bob distortion of normalized coordinates (x, y), and its Jacobian.
Vector2d distort(const std::array<double, 5>& k, double x, double y, Eigen::Matrix2d* J) {
  const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  if (J) {
    const double dr = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
    (*J)(0, 0) = radial + 2 * x * x * dr + 2 * p1 * y + 6 * p2 * x;
    (*J)(0, 1) = 2 * x * y * dr + 2 * p1 * x + 2 * p2 * y;
    (*J)(1, 0) = 2 * x * y * dr + 2 * p1 * x + 2 * p2 * y;
    (*J)(1, 1) = radial + 2 * y * y * dr + 6 * p1 * y + 2 * p2 * x;
  }
  return {xd, yd};
}

// Linear [0,1] -> sRGB-encoded 8 bit, tabulated: pow() per channel would cost more than
// the shading itself.
constexpr int kToneSize = 4096;
const std::array<std::uint8_t, kToneSize>& tone_table() {
  static const std::array<std::uint8_t, kToneSize> table = [] {
    std::array<std::uint8_t, kToneSize> t{};
    for (int i = 0; i < kToneSize; ++i) {
      const double c = static_cast<double>(i) / (kToneSize - 1);
      const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
      t[i] = static_cast<std::uint8_t>(std::lround(255.0 * s));
    }
    return t;
  }();
  return table;
}

// Clips linear radiance to [0, 1] and encodes it to 8 bit.
std::uint8_t tone_byte(float L) {
  const float v = std::min(1.0f, std::max(0.0f, L));
  return tone_table()[static_cast<int>(v * (kToneSize - 1) + 0.5f)];
}

Vector3f sky(const Vector3f& d, float brightness) {
  const Vector3f horizon(0.78f, 0.85f, 0.95f), zenith(0.22f, 0.42f, 0.85f);
  if (d.z() < 0) return horizon * (0.85f * brightness);  // below the horizon, past the ground
  const float t = std::sqrt(d.z());
  return (horizon + (zenith - horizon) * t) * brightness;
}

}  // namespace

CameraRenderer::RowPose CameraRenderer::row_pose(const core::SE3& T_world_camera, double time_s) {
  return {T_world_camera.rotation().matrix().cast<float>(),
          T_world_camera.translation().cast<float>(), time_s};
}

CameraRenderer::CameraRenderer(const RayCaster& caster, const sensors::CameraIntrinsics& intrinsics,
                               int supersample)
    : caster_(caster), K_(intrinsics), supersample_(supersample) {
  if (K_.width == 0 || K_.height == 0 || !(K_.fx > 0) || !(K_.fy > 0)) {
    throw std::invalid_argument("CameraRenderer: width, height, fx, fy must be positive");
  }
  if (supersample < 1 || supersample > 4) {
    throw std::invalid_argument("CameraRenderer: supersample must be in [1, 4]");
  }
  const int W = static_cast<int>(K_.width), H = static_cast<int>(K_.height);
  const int s = supersample_;
  pixel_rays_.assign(static_cast<std::size_t>(W) * H, Vector3f::Zero());
  if (s > 1) sub_rays_.assign(pixel_rays_.size() * s * s, Vector3f::Zero());
  tbb::parallel_for(0, H, [&](int row) {
    Vector3d ray;
    for (int col = 0; col < W; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * W + col;
      if (unproject(Vector2d(col, row), ray)) pixel_rays_[i] = ray.cast<float>();
      for (int k = 0; k < s * s && s > 1; ++k) {
        const Vector2d off((k % s + 0.5) / s - 0.5, (k / s + 0.5) / s - 0.5);
        if (unproject(Vector2d(col, row) + off, ray)) sub_rays_[i * s * s + k] = ray.cast<float>();
      }
    }
  });
}

bool CameraRenderer::project(const Vector3d& p, Vector2d& pixel) const {
  if (!(p.z() > 0)) return false;
  const Vector2d d = distort(K_.distortion, p.x() / p.z(), p.y() / p.z(), nullptr);
  pixel = Vector2d(K_.fx * d.x() + K_.cx, K_.fy * d.y() + K_.cy);
  return true;
}

bool CameraRenderer::unproject(const Vector2d& pixel, Vector3d& ray) const {
  const Vector2d target((pixel.x() - K_.cx) / K_.fx, (pixel.y() - K_.cy) / K_.fy);
  // Newton with step halving; converges to machine precision in a few steps for lenses
  // within their monotonic region.
  Vector2d x = target;
  Eigen::Matrix2d J;
  Vector2d r = target - distort(K_.distortion, x.x(), x.y(), &J);
  for (int it = 0; it < 50 && r.norm() > 1e-14; ++it) {
    if (std::abs(J.determinant()) < 1e-12) return false;
    const Vector2d step = J.inverse() * r;
    double alpha = 1.0;
    Vector2d xn, rn;
    Eigen::Matrix2d Jn;
    do {
      xn = x + alpha * step;
      rn = target - distort(K_.distortion, xn.x(), xn.y(), &Jn);
      alpha *= 0.5;
    } while (rn.norm() > r.norm() && alpha > 1e-6);
    if (rn.norm() >= r.norm()) break;  // stalled at round-off
    x = xn;
    r = rn;
    J = Jn;
  }
  // Converged (well below 1e-6 px) and on the branch where the model is locally invertible.
  if (r.norm() * std::max(K_.fx, K_.fy) > 1e-6 || J.determinant() <= 0) return false;
  ray = Vector3d(x.x(), x.y(), 1.0).normalized();
  return true;
}

cv::Mat CameraRenderer::render(const core::SE3& T_world_camera, const ShadingParams& shading,
                               cv::Mat* depth, double time_s) const {
  cv::Mat image;
  trace({row_pose(T_world_camera, time_s)}, shading, &image, nullptr, depth);
  return image;
}

cv::Mat CameraRenderer::render_linear(const std::vector<core::SE3>& T_world_camera_rows,
                                      const ShadingParams& shading,
                                      const std::vector<double>& row_times_s) const {
  if (T_world_camera_rows.size() != 1 && T_world_camera_rows.size() != K_.height)
    throw std::invalid_argument("CameraRenderer: give one pose or one per image row");
  if (!row_times_s.empty() && row_times_s.size() != T_world_camera_rows.size())
    throw std::invalid_argument("CameraRenderer: give one time per row pose");
  std::vector<RowPose> rows;
  rows.reserve(T_world_camera_rows.size());
  for (std::size_t r = 0; r < T_world_camera_rows.size(); ++r)
    rows.push_back(row_pose(T_world_camera_rows[r], row_times_s.empty() ? 0.0 : row_times_s[r]));
  cv::Mat linear;
  trace(rows, shading, nullptr, &linear, nullptr);
  return linear;
}

cv::Mat CameraRenderer::tone_map(const cv::Mat& linear) {
  CV_Assert(linear.type() == CV_32FC3);
  cv::Mat image(linear.rows, linear.cols, CV_8UC3);
  for (int row = 0; row < linear.rows; ++row) {
    const cv::Vec3f* in = linear.ptr<cv::Vec3f>(row);
    cv::Vec3b* out = image.ptr<cv::Vec3b>(row);
    for (int col = 0; col < linear.cols; ++col)
      for (int ch = 0; ch < 3; ++ch)
        out[col][ch] = tone_byte(in[col][ch]);
  }
  return image;
}

void CameraRenderer::trace(const std::vector<RowPose>& row_poses, const ShadingParams& shading,
                           cv::Mat* image, cv::Mat* linear, cv::Mat* depth) const {
  const int W = static_cast<int>(K_.width), H = static_cast<int>(K_.height);
  const int s = supersample_, ns = s * s;
  if (image) image->create(H, W, CV_8UC3);
  if (linear) linear->create(H, W, CV_32FC3);
  if (depth) depth->create(H, W, CV_32FC1);
  const auto pose_of = [&](int row) -> const RowPose& {
    return row_poses[row_poses.size() == 1 ? 0 : static_cast<std::size_t>(row)];
  };
  const Vector3f sun = shading.sun_direction.normalized();
  const float pixel_angle = 1.0f / (static_cast<float>(std::sqrt(K_.fx * K_.fy)) * s);
  const bool centre_depth = depth && s > 1;  // sub-samples miss the centre: cast it too

  // Bands of 4 rows, traced as 4 x 4 pixel tiles: each 16-ray packet is spatially
  // coherent, which Embree's packet traversal exploits.
  constexpr int kTile = 4;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, (H + kTile - 1) / kTile),
      [&](const tbb::blocked_range<int>& bands) {
        std::vector<Ray> rays;
        std::vector<Hit> hits;
        std::vector<Eigen::Vector2i> pixels;  // (col, row) per group of ns rays
        std::vector<Vector3f> albedo;
        std::vector<float> sun_term, ambient;
        std::vector<Ray> shadow_rays;
        std::vector<std::uint32_t> shadow_of;  // sample index per shadow ray
        std::vector<std::uint8_t> blocked;
        for (int band = bands.begin(); band < bands.end(); ++band) {
          const int r0 = band * kTile, r1 = std::min(H, r0 + kTile);
          rays.clear();
          pixels.clear();
          auto push = [&](const Vector3f& cam, int row) {
            const RowPose& pose = pose_of(row);
            Ray ray;
            ray.origin = pose.origin;
            ray.direction = cam.squaredNorm() > 0 ? Vector3f(pose.R * cam) : Vector3f::UnitZ();
            ray.max_range = cam.squaredNorm() > 0 ? 1e30f : -1.0f;  // inactive where undefined
            ray.time_s = pose.time_s;
            rays.push_back(ray);
          };
          for (int c0 = 0; c0 < W; c0 += kTile) {
            for (int row = r0; row < r1; ++row) {
              for (int col = c0; col < std::min(W, c0 + kTile); ++col) {
                const std::size_t i = static_cast<std::size_t>(row) * W + col;
                pixels.emplace_back(col, row);
                for (int k = 0; k < ns; ++k)
                  push(s > 1 ? sub_rays_[i * ns + k] : pixel_rays_[i], row);
              }
            }
          }
          const std::size_t n_shade = rays.size();
          if (centre_depth) {
            for (const auto& px : pixels)
              push(pixel_rays_[static_cast<std::size_t>(px.y()) * W + px.x()], px.y());
          }
          hits.resize(rays.size());
          caster_.cast(rays.data(), rays.size(), hits.data(), true);

          // Pass 1: albedo and sun term per sample, and the shadow rays of the sunlit ones.
          const std::size_t n_samples = pixels.size() * ns;
          albedo.assign(n_samples, Vector3f::Zero());
          sun_term.assign(n_samples, 0.0f);
          ambient.assign(n_samples, 0.0f);
          shadow_rays.clear();
          shadow_of.clear();
          for (std::size_t i = 0; i < n_samples; ++i) {
            const Ray& ray = rays[i];
            const Hit& hit = hits[i];
            if (ray.max_range < 0) continue;  // no ray for this sample: black
            if (!hit.valid) {
              albedo[i] = sky(ray.direction, shading.sky_brightness);
              ambient[i] = 1.0f;  // sky radiance is emitted, not lit
              continue;
            }
            const float cos_view = std::max(std::abs(hit.normal.dot(ray.direction)), 0.2f);
            albedo[i] = caster_.surface(hit, hit.distance * pixel_angle / cos_view).albedo;
            ambient[i] = shading.ambient;
            const float ndl = hit.normal.dot(sun);
            if (ndl <= 0) continue;
            sun_term[i] = shading.sun_intensity * ndl;
            if (shading.shadows) {
              // Offset along the normal (scaled with range: float precision of the point).
              shadow_rays.push_back({hit.point + hit.normal * (2e-3f + 1e-5f * hit.distance), sun,
                                     1e30f, ray.time_s});
              shadow_of.push_back(static_cast<std::uint32_t>(i));
            }
          }
          blocked.resize(shadow_rays.size());
          caster_.occluded(shadow_rays.data(), shadow_rays.size(), blocked.data());
          for (std::size_t j = 0; j < shadow_of.size(); ++j) {
            if (blocked[j]) sun_term[shadow_of[j]] = 0.0f;
          }
          // Pass 2: average the samples in linear radiance, then expose and tone-map.
          for (std::size_t g = 0; g < pixels.size(); ++g) {
            Vector3f sum = Vector3f::Zero();
            for (int k = 0; k < ns; ++k) {
              const std::size_t i = g * ns + k;
              sum += albedo[i] * (ambient[i] + sun_term[i]);
            }
            const Vector3f L = sum * (shading.exposure / static_cast<float>(ns));
            const int col = pixels[g].x(), row = pixels[g].y();
            if (linear) linear->at<cv::Vec3f>(row, col) = cv::Vec3f(L[0], L[1], L[2]);
            if (image) {
              cv::Vec3b& out = image->at<cv::Vec3b>(row, col);
              for (int ch = 0; ch < 3; ++ch)
                out[ch] = tone_byte(L[ch]);
            }
            if (depth) {
              const std::size_t k = centre_depth ? n_shade + g : g;
              const Vector3f& cam = pixel_rays_[static_cast<std::size_t>(row) * W + col];
              depth->at<float>(row, col) = hits[k].valid ? hits[k].distance * cam.z() : 0.0f;
            }
          }
        }
      });
}

}  // namespace rmgs::sim
