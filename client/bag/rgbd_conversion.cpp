#include "bag/rgbd_conversion.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "core/config_node.hpp"
#include "core/error.hpp"

namespace rmgs::bag {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw core::InputError("rgbd: " + what);
}

// Depth values that are no measurement: 0 (3DMatch, TUM RGB-D) and 65535 (7-Scenes).
constexpr std::uint16_t kNoDepth = 0;
constexpr std::uint16_t kInvalidDepth = 65535;

// All whitespace-separated numbers of a small text file; fails naming the file on a
// missing file or a token that is not a finite number.
std::vector<double> read_numbers(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) fail(path + ": cannot open the " + std::string(what) + " file");
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != tok.size() || !std::isfinite(x))
      fail(path + ": '" + tok + "' is not a finite number (" + what + ")");
    v.push_back(x);
  }
  return v;
}

// The IHDR fields of a PNG file, read from its first 26 bytes (no decoding).
struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;  // color type 0 gray, 2 RGB, 3 palette, 4 gray+A, 6 RGBA
};

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) |
         std::uint32_t(p[3]);
}

PngHeader read_png_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path + ": cannot open");
  unsigned char b[26] = {};
  in.read(reinterpret_cast<char*>(b), sizeof b);
  static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != static_cast<std::streamsize>(sizeof b) || !std::equal(kSig, kSig + 8, b) ||
      !std::equal(b + 12, b + 16, "IHDR"))
    fail(path + ": not a PNG file");
  PngHeader h;
  h.width = be32(b + 16);
  h.height = be32(b + 20);
  h.bit_depth = b[24];
  h.color_type = b[25];
  if (h.width == 0 || h.height == 0) fail(path + ": PNG with zero size");
  return h;
}

std::string size_text(std::uint32_t w, std::uint32_t h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

void check_options(const RgbdConversionOptions& o) {
  if (o.start_ns <= 0) fail("--start-ns must be > 0 (got " + std::to_string(o.start_ns) + ")");
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz) || o.rate_hz > 1e6)
    fail("--rate must be in (0, 1e6] Hz (got " + std::to_string(o.rate_hz) + ")");
  if (!(o.depth_scale > 0) || !std::isfinite(o.depth_scale))
    fail("--depth-scale must be > 0 (got " + std::to_string(o.depth_scale) + ")");
  if (o.stride < 1) fail("--stride must be >= 1 (got " + std::to_string(o.stride) + ")");
  if (!(o.max_depth_m >= 0) || !std::isfinite(o.max_depth_m))
    fail("--max-depth must be >= 0 m, 0 for no limit (got " + std::to_string(o.max_depth_m) + ")");
  if (o.points_topic.empty() || o.image_topic.empty() || o.points_topic == o.image_topic)
    fail("the points and image topics must be two different, non-empty names");
}

std::string tum_line(core::TimeNs stamp, const core::SE3& T) {
  const auto q = T.rotation().wxyz();
  const double s = q[0] < 0 ? -1.0 : 1.0;  // q and -q are the same rotation; keep w >= 0
  const core::Vec3& p = T.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%" PRId64 ".%09" PRId64 " %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                stamp / core::kNsPerSecond, stamp % core::kNsPerSecond, p.x(), p.y(), p.z(),
                s * q[1], s * q[2], s * q[3], s * q[0]);
  return buf;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) fail(path.string() + ": cannot be written");
}

std::string num(double v) {
  return core::format_number(v);
}

std::string yaml_quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string dataset_yaml(const std::string& name, const RgbdConversionOptions& o, bool held_out) {
  std::string y =
      "# Written by rmgs-bag from-rgbd: depth back-projected into the camera frame "
      "as a\n# PointCloud2 \"LiDAR\", the RGB image as sensor_msgs/Image; no IMU "
      "(run with --poses).\n";
  y += "name: " + yaml_quote(name) + "\n";
  y += "lidar:\n  topic: " + yaml_quote(o.points_topic) +
       "\n  type: sensor_msgs/PointCloud2\n  time_field: t\n  time_unit: ns\n";
  y += "camera:\n  topic: " + yaml_quote(o.image_topic) + "\n  type: sensor_msgs/Image\n";
  if (held_out) y += "evaluation:\n  held_out_stamps: held_out.txt\n";
  return y;
}

std::string sensors_yaml(const std::string& name, const sensors::SensorConfig& c) {
  const auto& K = c.camera;
  std::string y =
      "# Written by rmgs-bag from-rgbd. The points are in the camera frame and the \"IMU\" "
      "body is\n# the camera itself, so both extrinsics are the identity.\n";
  y += "name: " + yaml_quote(name) + "\n";
  y += "camera:\n  enabled: true\n  model: pinhole\n";
  y += "  width: " + std::to_string(K.width) + "\n  height: " + std::to_string(K.height) + "\n";
  y += "  fx: " + num(K.fx) + "\n  fy: " + num(K.fy) + "\n  cx: " + num(K.cx) +
       "\n  cy: " + num(K.cy) + "\n";
  y += "  distortion: [0, 0, 0, 0, 0]  # the frames are already undistorted\n";
  y += "extrinsics:\n"
       "  T_imu_lidar: {translation: [0, 0, 0], rotation_wxyz: [1, 0, 0, 0]}\n"
       "  T_imu_camera: {translation: [0, 0, 0], rotation_wxyz: [1, 0, 0, 0]}\n";
  y += "imu:\n"
       "  # There is no IMU in this dataset (no imu topic): these are placeholders, the\n"
       "  # loader's defaults (FAST-LIVO2 Avia as densities); run with --poses.\n";
  y += "  accel_unit: mps2\n  rate_hz: " + num(c.imu_noise.rate_hz) +
       "\n  gyro_noise_density: " + num(c.imu_noise.gyro_noise_density) +
       "\n  accel_noise_density: " + num(c.imu_noise.accel_noise_density) +
       "\n  gyro_bias_random_walk: " + num(c.imu_noise.gyro_bias_random_walk) +
       "\n  accel_bias_random_walk: " + num(c.imu_noise.accel_bias_random_walk) + "\n";
  y += "time_offsets:\n  lidar_ns: 0\n  camera_ns: 0\n";
  y += "lidar:\n  blind_range_m: " + num(c.lidar_blind_range_m) +
       "  # Kinect-class depth starts at ~0.3-0.5 m; drops only near noise\n";
  return y;
}

}  // namespace

std::size_t RgbdConversionResult::total_points() const {
  return std::accumulate(points_per_frame.begin(), points_per_frame.end(), std::size_t{0});
}

std::string resolve_rgbd_frames_dir(const std::string& dir) {
  static const std::regex kColor(R"(frame-(\d+)\.color\.png)");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir + ": not a directory");
  const auto has_frames = [&](const fs::path& d) {
    for (const auto& e : fs::directory_iterator(d))
      if (e.is_regular_file() && std::regex_match(e.path().filename().string(), kColor))
        return true;
    return false;
  };
  if (has_frames(dir)) return dir;
  std::vector<fs::path> seqs;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory() && e.path().filename().string().rfind("seq-", 0) == 0 &&
        has_frames(e.path()))
      seqs.push_back(e.path());
  if (seqs.size() == 1) return seqs.front().string();
  if (seqs.empty()) fail(dir + ": no frame-NNNNNN.color.png files (nor a seq-*/ folder with them)");
  std::sort(seqs.begin(), seqs.end());
  std::string names;
  for (const auto& s : seqs)
    names += " " + s.filename().string();
  fail(dir + ": several sequences with frames (" + names.substr(1) + "); pass one of them");
}

std::vector<RgbdFrameFiles> find_rgbd_frames(const std::string& dir) {
  static const std::regex kColor(R"(frame-(\d+)\.color\.png)");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir + ": not a directory");
  std::vector<RgbdFrameFiles> frames;
  std::set<int> numbers;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    std::smatch m;
    if (!e.is_regular_file() || !std::regex_match(name, m, kColor)) continue;
    const std::string digits = m[1].str();
    if (digits.size() > 9) fail(e.path().string() + ": frame number too long");
    RgbdFrameFiles f;
    f.number = std::stoi(digits);
    if (!numbers.insert(f.number).second)
      fail(e.path().string() + ": frame number " + std::to_string(f.number) +
           " appears twice (names with different zero padding)");
    const std::string stem = "frame-" + digits;
    f.color = e.path().string();
    f.depth = (fs::path(dir) / (stem + ".depth.png")).string();
    f.pose = (fs::path(dir) / (stem + ".pose.txt")).string();
    frames.push_back(f);
  }
  if (frames.empty()) fail(dir + ": no frame-NNNNNN.color.png files");
  std::sort(frames.begin(), frames.end(),
            [](const RgbdFrameFiles& a, const RgbdFrameFiles& b) { return a.number < b.number; });
  for (const auto& f : frames) {
    if (!fs::is_regular_file(f.depth, ec)) fail(f.depth + ": missing (depth of " + f.color + ")");
    if (!fs::is_regular_file(f.pose, ec)) fail(f.pose + ": missing (pose of " + f.color + ")");
  }
  return frames;
}

sensors::CameraIntrinsics read_rgbd_intrinsics(const std::string& path) {
  const auto v = read_numbers(path, "intrinsics");
  if (v.size() != 9)
    fail(path + ": expected a 3x3 matrix (9 numbers), found " + std::to_string(v.size()));
  if (v[6] != 0 || v[7] != 0 || v[8] != 1) fail(path + ": the last row of K must be 0 0 1");
  if (v[3] != 0) fail(path + ": K(1,0) must be 0");
  if (v[1] != 0) fail(path + ": non-zero skew K(0,1) is not supported by the pinhole model");
  if (!(v[0] > 0) || !(v[4] > 0)) fail(path + ": fx and fy must be > 0");
  sensors::CameraIntrinsics K;
  K.fx = v[0];
  K.cx = v[2];
  K.fy = v[4];
  K.cy = v[5];
  return K;
}

core::SE3 read_rgbd_pose(const std::string& path) {
  const auto v = read_numbers(path, "pose");
  if (v.size() != 16)
    fail(path + ": expected a 4x4 matrix (16 numbers), found " + std::to_string(v.size()));
  core::Mat4 M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      M(r, c) = v[4 * r + c];
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
    fail(path + ": the last row must be 0 0 0 1");
  const core::Mat3 R = M.topLeftCorner<3, 3>();
  const double ortho = (R * R.transpose() - core::Mat3::Identity()).norm();
  if (ortho > 1e-3 || R.determinant() <= 0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (|R Rt - I| = %.3g, det = %.3g)", ortho, R.determinant());
    fail(path + ": the rotation block is not a rotation" + std::string(buf));
  }
  return core::SE3::from_matrix(M);
}

sensors::SensorConfig rgbd_sensor_config(const sensors::CameraIntrinsics& K) {
  sensors::SensorConfig c;
  c.name = "rgbd";
  c.has_camera = true;
  c.camera = K;
  c.camera.distortion = {};
  c.T_imu_lidar = core::SE3();
  c.T_imu_camera = core::SE3();
  c.accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  // Placeholders: there is no IMU; the loader's defaults (FAST-LIVO2 Avia as densities).
  c.imu_noise = sensors::ImuNoise{};
  c.lidar_blind_range_m = 0.1;  // Kinect-class depth starts at ~0.3-0.5 m
  return c;
}

RgbdConversionResult convert_rgbd_folder(const std::string& dir, const std::string& out_dir,
                                         const RgbdConversionOptions& o) {
  check_options(o);
  RgbdConversionResult res;
  res.frames_dir = resolve_rgbd_frames_dir(dir);
  const auto frames = find_rgbd_frames(res.frames_dir);

  // Intrinsics: the option, else beside the frames, else one folder up (3DMatch).
  if (!o.intrinsics_path.empty()) {
    res.intrinsics_path = o.intrinsics_path;
  } else {
    const fs::path here = fs::path(res.frames_dir) / "camera-intrinsics.txt";
    const fs::path up = fs::path(res.frames_dir).parent_path() / "camera-intrinsics.txt";
    if (fs::exists(here))
      res.intrinsics_path = here.string();
    else if (fs::exists(up))
      res.intrinsics_path = up.string();
    else
      fail(here.string() + ": missing (nor in the parent folder; or pass --intrinsics)");
  }
  sensors::CameraIntrinsics K = read_rgbd_intrinsics(res.intrinsics_path);

  // Validate everything before writing: poses, image headers (sizes, formats), held-out.
  std::vector<core::SE3> poses;
  poses.reserve(frames.size());
  for (const auto& f : frames) {
    poses.push_back(read_rgbd_pose(f.pose));
    const PngHeader c = read_png_header(f.color);
    if (c.bit_depth != 8 || (c.color_type != 2 && c.color_type != 6))
      fail(f.color + ": expected an 8-bit RGB or RGBA PNG (bit depth " +
           std::to_string(c.bit_depth) + ", color type " + std::to_string(c.color_type) + ")");
    const PngHeader d = read_png_header(f.depth);
    if (d.bit_depth != 16 || d.color_type != 0)
      fail(f.depth + ": expected a 16-bit single-channel PNG (bit depth " +
           std::to_string(d.bit_depth) + ", color type " + std::to_string(d.color_type) + ")");
    if (res.width == 0) {
      res.width = c.width;
      res.height = c.height;
    }
    if (c.width != res.width || c.height != res.height)
      fail(f.color + ": " + size_text(c.width, c.height) + ", but the first frame is " +
           size_text(res.width, res.height));
    if (d.width != c.width || d.height != c.height)
      fail(f.depth + ": " + size_text(d.width, d.height) + ", but its color image is " +
           size_text(c.width, c.height));
  }
  K.width = res.width;
  K.height = res.height;
  if (K.cx < 0 || K.cx > res.width || K.cy < 0 || K.cy > res.height)
    fail(res.intrinsics_path + ": principal point (" + num(K.cx) + ", " + num(K.cy) +
         ") lies outside the " + size_text(res.width, res.height) + " images");

  std::set<int> held_out_numbers;
  for (int n : o.held_out) {
    const bool known = std::any_of(frames.begin(), frames.end(),
                                   [n](const RgbdFrameFiles& f) { return f.number == n; });
    if (!known)
      fail("--held-out " + std::to_string(n) + ": no frame-" + std::to_string(n) + " in " +
           res.frames_dir);
    held_out_numbers.insert(n);
  }
  if (!held_out_numbers.empty() && held_out_numbers.size() == frames.size())
    fail("--held-out names every frame: nothing would be left to map");

  const double period_ns = 1e9 / o.rate_hz;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double offset = std::round(static_cast<double>(i) * period_ns);
    if (offset > 9.2e18 - static_cast<double>(o.start_ns)) fail("stamps overflow int64 ns");
    res.stamps.push_back(o.start_ns + static_cast<core::TimeNs>(offset));
    res.frame_numbers.push_back(frames[i].number);
    if (held_out_numbers.count(frames[i].number)) res.held_out_stamps.push_back(res.stamps[i]);
  }
  for (std::size_t i = 1; i < res.stamps.size(); ++i)
    if (res.stamps[i] <= res.stamps[i - 1]) fail("--rate is too high: stamps do not increase");

  // Output.
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir, ec)) fail(out_dir + ": cannot create the output directory");
  const fs::path out(out_dir);
  res.bag_path = (out / "rgbd.bag").string();
  res.dataset_path = (out / "dataset.yaml").string();
  res.sensors_path = (out / "sensors.yaml").string();
  res.groundtruth_path = (out / "groundtruth.tum").string();
  res.held_out_path = (out / "held_out.txt").string();

  DatasetConfig dataset;
  dataset.name = "rgbd";
  dataset.lidar_topic = o.points_topic;
  dataset.lidar_type = kPointCloud2Type;
  dataset.camera_topic = o.image_topic;
  dataset.camera_type = kImageType;

  // The bag goes to a temporary name, renamed when complete, so a failure leaves no bag
  // that looks whole.
  const std::string partial = res.bag_path + ".partial";
  try {
    BagWriter writer(partial, dataset, o.compression);
    const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
    const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
    const double inv_scale = 1.0 / o.depth_scale;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto& f = frames[i];
      const cv::Mat bgr = cv::imread(f.color, cv::IMREAD_COLOR);
      if (bgr.empty() || bgr.type() != CV_8UC3) fail(f.color + ": cannot be decoded");
      const cv::Mat depth = cv::imread(f.depth, cv::IMREAD_UNCHANGED);
      if (depth.empty() || depth.type() != CV_16UC1)
        fail(f.depth + ": cannot be decoded as 16-bit depth");
      if (static_cast<std::uint32_t>(bgr.cols) != res.width ||
          static_cast<std::uint32_t>(bgr.rows) != res.height || depth.cols != bgr.cols ||
          depth.rows != bgr.rows)
        fail(f.color + ": decoded size differs from its PNG header");

      sensors::CameraImage img;
      img.stamp = res.stamps[i];
      img.encoding = sensors::ImageEncoding::kRgb8;
      img.width = res.width;
      img.height = res.height;
      img.data.resize(static_cast<std::size_t>(res.width) * res.height * 3);
      for (int v = 0; v < bgr.rows; ++v) {
        const std::uint8_t* s = bgr.ptr<std::uint8_t>(v);
        std::uint8_t* d = img.data.data() + static_cast<std::size_t>(v) * res.width * 3;
        for (int u = 0; u < bgr.cols; ++u, s += 3, d += 3) {
          d[0] = s[2];
          d[1] = s[1];
          d[2] = s[0];
        }
      }

      sensors::LidarScan scan;
      scan.stamp = res.stamps[i];
      scan.frame_id = "camera";
      for (int v = 0; v < depth.rows; v += o.stride) {
        const std::uint16_t* drow = depth.ptr<std::uint16_t>(v);
        const std::uint8_t* crow = img.data.data() + static_cast<std::size_t>(v) * res.width * 3;
        for (int u = 0; u < depth.cols; u += o.stride) {
          if (drow[u] == kNoDepth || drow[u] == kInvalidDepth) continue;
          const double z = drow[u] * inv_scale;
          if (o.max_depth_m > 0 && z > o.max_depth_m) continue;
          sensors::LidarPoint p;
          p.z = static_cast<float>(z);
          p.x = (static_cast<float>(u) - cx) * p.z / fx;
          p.y = (static_cast<float>(v) - cy) * p.z / fy;
          const std::uint8_t* rgb = crow + 3 * u;
          p.intensity = 0.299f * rgb[0] + 0.587f * rgb[1] + 0.114f * rgb[2];  // BT.601 luma
          scan.points.push_back(p);
        }
      }
      res.points_per_frame.push_back(scan.points.size());
      writer.write(scan);
      writer.write(img);
    }
    writer.close();
  } catch (...) {
    fs::remove(partial, ec);
    throw;
  }
  fs::rename(partial, res.bag_path, ec);
  if (ec) fail(res.bag_path + ": cannot rename the finished bag: " + ec.message());

  const std::string name = fs::path(res.frames_dir).filename().string();
  write_text(res.dataset_path, dataset_yaml("rgbd " + name, o, !res.held_out_stamps.empty()));
  write_text(res.sensors_path, sensors_yaml("rgbd " + name, rgbd_sensor_config(K)));
  std::string gt =
      "# t tx ty tz qx qy qz qw (s, m, quaternion x y z w; T_world_imu = "
      "T_world_camera)\n";
  for (std::size_t i = 0; i < frames.size(); ++i)
    gt += tum_line(res.stamps[i], poses[i]);
  write_text(res.groundtruth_path, gt);
  std::string held = "# held-out image stamps (ns), frames";
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (held_out_numbers.count(frames[i].number)) held += " " + std::to_string(frames[i].number);
  held += held_out_numbers.empty() ? " (none)\n" : "\n";
  for (core::TimeNs t : res.held_out_stamps)
    held += std::to_string(t) + "\n";
  write_text(res.held_out_path, held);
  return res;
}

}  // namespace rmgs::bag
