// The sequential IESKF front-end (FAST-LIVO2's pipeline): IMU initialization, forward
// propagation to each update time, undistortion of the LiDAR points cut at that time, the
// LiDAR update against the voxel map, the visual update at image times, the map update,
// and a FrontendFrame per update. Packets must come in stamp order per stream (the bag
// reader and the service's synchronizer guarantee it); frames and units per DESIGN.md §4.
#pragma once

#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "frontend/camera_image.hpp"
#include "frontend/frontend_config.hpp"
#include "frontend/frontend_frame.hpp"
#include "frontend/imu/imu_initializer.hpp"
#include "frontend/imu/imu_propagation.hpp"
#include "frontend/imu/undistortion.hpp"
#include "frontend/lidar/voxel_map.hpp"
#include "frontend/lidar_cut.hpp"
#include "frontend/visual/visual_update.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

struct EstimatorStatus {
  bool initialized = false;
  std::string init_message;  // the IMU initializer's progress while not initialized
  std::uint64_t frames = 0;
  std::uint64_t lio_rejected = 0;    // updates left at the propagated prior
  std::uint64_t visual_applied = 0;  // updates refined by the visual update
  // Of those, the ones whose pull on the LiDAR's pose was limited (visual.max_correction_nis):
  // the camera disagreed with the LiDAR.
  std::uint64_t visual_limited = 0;
  std::uint64_t recoveries = 0;          // divergences reset to the last good state
  std::uint64_t images_dropped = 0;      // before initialization or older than the state
  std::uint64_t lidar_only_updates = 0;  // livo: camera timeouts
  std::uint64_t imu_long_gaps = 0;       // propagation steps longer than propagation.max_gap_s
  std::uint64_t imu_skipped = 0;         // IMU samples skipped: non-finite or not later
  // Moving objects (docs/frontend.md): LiDAR rows down-weighted by lio.robust_sigma, and
  // what free-space evidence removed from the voxel map.
  std::uint64_t lio_downweighted = 0;
  std::uint64_t free_space_rays = 0;
  std::uint64_t map_planes_cleared = 0;
  std::uint64_t map_voxels_cleared = 0;
  std::size_t map_voxels = 0;
  std::size_t map_bytes = 0;
  std::string last_note;
};

class Estimator {
 public:
  // Throws core::ConfigError when the config is invalid for the rig (e.g. livo without a
  // camera falls back to lio with a warning instead). The IMU noise comes from the rig's
  // densities, overridden by the keys set in config.propagation (resolve_propagation).
  Estimator(const FrontendConfig& config, const sensors::SensorConfig& rig);
  ~Estimator();

  // Feeds one packet; appends the frames that became ready to `out`.
  void push(const sensors::SensorPacket& packet, std::vector<FrontendFrame>* out);
  // Processes whatever is still pending (end of stream) and waits for the map insertion.
  void finish(std::vector<FrontendFrame>* out);

  const EstimatorStatus& status() const { return status_; }
  FrontendMode mode() const { return config_.mode; }
  // The configuration in effect: `config` as adjusted for the rig, and the propagation's
  // noise as resolved from the rig and the overrides.
  const FrontendConfig& config() const { return config_; }
  const PropagationConfig& propagation_config() const { return propagation_; }
  // The latest state estimate (valid once initialized).
  const Belief& belief() const { return belief_; }
  // The online camera calibration over time (livo; empty until a visual update applied),
  // and when it was held after a reset (held_at(), visual.calibration.hold_after_reset).
  const CameraCalibrationTrace& calibration_trace() const { return calibration_; }

 private:
  struct Request {
    core::TimeNs t = 0;                         // update time, IMU clock
    std::optional<sensors::CameraImage> image;  // livo image updates
    double scheduled_time_correction_s = 0;     // the camera time correction t was set with
  };
  void on_imu(const sensors::ImuSample& s);
  void on_lidar(const sensors::LidarScan& s);
  void on_image(const sensors::CameraImage& im);
  void drain(std::vector<FrontendFrame>* out, bool final);
  bool ready(const Request& r) const;
  void process(const Request& r, std::vector<FrontendFrame>* out);
  void recover(FrontendFrame& f, const char* why);
  void count_imu_trouble(const PropagationResult& prop, core::TimeNs t);
  // Resets to the last good state (recover) when an update or the state looks diverged.
  void check_divergence(FrontendFrame& f, bool lio_diverged, core::TimeNs t);
  core::Vec3 body_rate() const;  // rad/s, IMU frame, bias removed, at the last update
  void join_map_update();
  // The LiDAR extrinsic's estimate and covariance block; after a visual update they are
  // put back as they were before it (estimator.cpp).
  struct LidarExtrinsicBlock {
    core::SE3 correction;
    core::Mat6 P;
  };
  LidarExtrinsicBlock lidar_extrinsic_block() const;
  void restore_lidar_extrinsic(const LidarExtrinsicBlock& before);
  // Whether the camera calibration is estimated at `t` (livo, something to estimate, past
  // settle_s, not held after a reset: calibration_trace().held_at()).
  bool calibration_estimated_at(core::TimeNs t) const;
  // The camera in I for the image of the update just done (FrontendFrame::T_imu_camera).
  core::SE3 frame_T_imu_camera(const Request& r) const;

  FrontendConfig config_;
  sensors::SensorConfig rig_;
  PropagationConfig propagation_;
  ImuInitializer init_;
  std::unique_ptr<ImuPropagator> propagator_;
  UndistortionConfig undistortion_;
  VoxelMap map_;
  std::future<void> map_job_;          // the last frame's map insertion, running in the background
  FreeSpaceStats map_job_free_space_;  // written by map_job_, read once it is joined
  std::uint64_t map_updates_ = 0;
  LidarCutBuffer lidar_;
  ImageUndistorter undistorter_;
  std::unique_ptr<VisualUpdate> visual_;  // livo only
  std::deque<sensors::ImuSample> imu_;
  std::deque<Request> requests_;
  core::TimeNs imu_latest_ = INT64_MIN;
  core::TimeNs last_update_ = INT64_MIN;
  core::TimeNs initialized_at_ = 0;  // the IMU sample that initialized the filter
  Belief belief_, last_good_;
  bool have_belief_ = false;
  std::uint64_t next_frame_id_ = 0;
  EstimatorStatus status_;
  CameraCalibrationTrace calibration_;
};

}  // namespace rmgs::frontend
