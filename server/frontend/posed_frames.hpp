// FrontendFrames from a sensor stream and GIVEN poses (e.g. ground truth from a TUM file),
// without running the filter: the same frames the Estimator hands the mapping back-end
// (points undistorted into I at the frame time and placed in W, per-point covariances,
// undistorted image, LiDAR depth image, point colours), with the poses interpolated from
// the samples. IMU samples are not needed (they are ignored and counted), so any stream of
// LiDAR scans (+ camera images) works, e.g. an RGB-D recording converted to a bag with
// identity extrinsics and points in the camera frame. Frames and units per DESIGN.md §4.
//
// Frames: when the rig has a camera, one per image at its stamp plus the rig's camera time
// offset (whatever config.mode says: the mode is the filter's), with the LiDAR points
// measured since the previous frame up to that time (cut as the Estimator cuts them); with
// no image for config.camera_timeout_s a LiDAR-only frame runs at the next scan start, as
// in the Estimator's livo mode. Without a camera, one frame per scan at its end stamp.
// An image waits until the LiDAR stream has passed its time (its points are complete), or
// until a packet more than kLidarWaitNs newer arrives (a stalled LiDAR stream), or finish().
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"
#include "frontend/camera_image.hpp"
#include "frontend/frontend_config.hpp"
#include "frontend/frontend_frame.hpp"
#include "frontend/lidar_cut.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

// A given pose: T_world_imu at `stamp` (IMU clock, ns).
struct PoseSample {
  core::TimeNs stamp = 0;
  core::SE3 T_world_imu;
};

// Throws std::invalid_argument naming the sample index when the samples are empty, their
// stamps not strictly increasing, a translation or rotation not finite, or a rotation
// quaternion not unit length (|‖q‖ - 1| > 1e-6).
void validate_pose_samples(const std::vector<PoseSample>& poses);

// T_world_imu at t: linear in translation and slerp in rotation between the samples around
// t. `poses` valid (above) and t within [front().stamp, back().stamp], else
// std::out_of_range. `hint` (optional) is the index of the segment found last: successive
// times close to each other then need no search.
core::SE3 interpolate_pose(const std::vector<PoseSample>& poses, core::TimeNs t,
                           std::size_t* hint = nullptr);

struct PosedFrameStatus {
  std::uint64_t frames = 0;
  std::uint64_t lidar_only_frames = 0;  // of which: camera rig, no image for camera_timeout_s
  // Images not turned into frames: not after the previous frame, before the first LiDAR
  // point, outside the pose samples, undecodable, or the rig has no camera.
  std::uint64_t images_skipped = 0;
  std::uint64_t scans_skipped = 0;  // LiDAR-only frames outside the pose samples
  std::uint64_t imu_ignored = 0;
  std::uint64_t points = 0;                // output points (downsampled), all frames
  std::uint64_t points_outside_poses = 0;  // measured outside the pose samples: dropped
  std::string last_skip;                   // why the last image or scan was skipped
};

class PosedFrameBuilder {
 public:
  // Pose variance (rad², m²) of every frame's pose_cov and of the world point covariances:
  // given poses are taken as exact (tiny rather than zero keeps pose_cov invertible).
  static constexpr double kPoseVariance = 1e-8;
  // An image waits at most this long (IMU clock, ns) behind the newest packet for the LiDAR
  // stream to pass its time (chosen: 10 scan periods at 10 Hz).
  static constexpr core::TimeNs kLidarWaitNs = core::kNsPerSecond;
  // v_world is the central difference of the positions this far (ns) either side of the
  // frame time, clamped to the samples (chosen: half a 10 Hz frame period).
  static constexpr core::TimeNs kVelocityHalfWindowNs = 50'000'000;

  // Uses config.lio (downsampling, point noise), config.camera_timeout_s and
  // config.color_occlusion_m. Throws std::invalid_argument for invalid poses
  // (validate_pose_samples).
  PosedFrameBuilder(const FrontendConfig& config, const sensors::SensorConfig& rig,
                    std::vector<PoseSample> poses);

  // Feeds one packet (in stamp order per stream); appends the frames that became ready.
  void push(const sensors::SensorPacket& packet, std::vector<FrontendFrame>* out);
  // Processes the images still waiting (end of stream).
  void finish(std::vector<FrontendFrame>* out);

  const PosedFrameStatus& status() const { return status_; }
  // Whether frames come at image times (the rig has a camera).
  bool uses_images() const { return rig_.has_camera; }
  const std::vector<PoseSample>& poses() const { return poses_; }

 private:
  struct Request {
    core::TimeNs t = 0;  // frame time, IMU clock
    std::optional<sensors::CameraImage> image;
  };
  void on_lidar(const sensors::LidarScan& scan);
  void on_image(const sensors::CameraImage& image);
  void drain(std::vector<FrontendFrame>* out, bool final);
  void process(const Request& r, std::vector<FrontendFrame>* out);
  void skip(const Request& r, std::string why);
  core::TimeNs last_request_time() const;

  FrontendConfig config_;
  sensors::SensorConfig rig_;
  std::vector<PoseSample> poses_;
  LidarCutBuffer lidar_;
  ImageUndistorter undistorter_;
  std::deque<Request> requests_;
  core::TimeNs lidar_first_ = INT64_MIN;  // the first scan's start, IMU clock
  core::TimeNs newest_ = INT64_MIN;       // the newest packet time seen, IMU clock
  core::TimeNs last_frame_ = INT64_MIN;   // the last frame (or skipped cut) time
  std::uint64_t next_frame_id_ = 0;
  PosedFrameStatus status_;
};

}  // namespace rmgs::frontend
