# Front-end settings (rmgs-odometry --config, and the server's pipeline). Every key is
# optional; the values below are the built-in defaults (FAST-LIVO2's Avia configuration
# where it has one; the headers under server/frontend/ say where each comes from).
frontend:
  mode: livo                 # lio: LiDAR-inertial, updates at scan ends; livo: at image times
  camera_timeout_s: 0.25     # livo: LiDAR-only update when no image came for this long
  max_speed_mps: 40.0        # divergence: reset to the last good state beyond these
  max_position_std_m: 10.0
  max_velocity_mismatch_mps: 2.0   # velocity vs the motion since the last good state
  recovery_rot_var: 0.01    # added to the reset state's covariance (rad², m², (m/s)²)
  recovery_pos_var: 1.0
  recovery_vel_var: 1.0
  color_occlusion_m: 0.3     # a point this far behind the depth image's return keeps no colour
  imu_init:
    window_samples: 100      # static samples (0.5 s at 200 Hz)
    max_gyro_norm: 0.1       # rad/s: above it the window restarts
    max_accel_std: 0.2       # m/s², of 50 ms block means
    static_block_s: 0.05     # s: averages out vibration above ~10 Hz, not motion
    max_gravity_deviation: 0.5
    timeout_s: 5.0           # then initialize from the quietest window, with a warning
  propagation:
    # The IMU noise is the rig's (sensors.yaml imu: densities, converted to per-sample
    # variances at its rate_hz). Each of these four, when given, overrides the rig's value,
    # in FAST-LIVO2's per-sample units (FAST-LIVO2 Avia's values shown; the avia_livo2 rig
    # gives the same):
    # acc_cov: 0.5           # (m/s²)²: accel white noise, enters as acc_cov · dt² per step
    # gyr_cov: 0.3           # (rad/s)²: gyro white noise
    # b_acc_cov: 0.0001      # (m/s³)²: accel bias random walk
    # b_gyr_cov: 0.0001      # (rad/s²)²: gyro bias random walk
    inv_expo_cov: 0.2
    max_gap_s: 0.1
  voxel_map:
    voxel_size_m: 0.5
    max_layer: 2
    layer_init_points: [5, 5, 5]
    max_points: 50
    min_eigen_value: 0.0025
    refit_every: 5
    sigma_num: 3.0
    sliding_enabled: true    # bounded memory: voxels beyond half_map_size_m are dropped
    half_map_size_m: 100.0
    sliding_threshold_m: 8.0
    max_voxels: 0            # hard cap (0: none); the farthest are evicted past it
    free_space:              # planes that later beams see through leave the map (movers)
      enabled: true
      rays_per_scan: 1000    # beams walked per scan (the cost bound)
      margin_m: 0.1          # a return this far behind a plane sees it through
      clear_after_scans: 3   # scans seen through, with no hit between, before it is removed
      max_range_m: 40.0      # beams are walked this far from the sensor
  lio:
    max_iterations: 5
    converge_rot_deg: 0.01
    converge_pos_m: 0.001
    downsample_m: 0.1
    weight_eps: 0.001
    robust_sigma: 0.0        # Huber on r/σ beyond this (0: off; moving objects, docs/frontend.md)
    wide_gate_prior_std_m: 0.1   # keep the wide association gate while the prior is this uncertain
    wide_gate_step_m: 0.05
    wide_gate_step_deg: 0.5
    min_matched_ratio: 0.1
    max_rms_sigma: 10.0
    max_correction_m: 0.5    # innovation check: beyond both this and 5 sigma of the prior
    max_correction_deg: 5.0
    max_correction_sigma: 5.0
    noise:
      range_std_m: 0.02
      bearing_std_deg: 0.05
    estimate_extrinsic_rotation: false     # online LiDAR-IMU extrinsic (docs/frontend.md)
    estimate_extrinsic_translation: false
    extrinsic_prior_rotation_deg: 0.5      # 1 sigma of sensors.yaml's
    extrinsic_prior_translation_m: 0.03
  visual:
    pyramid_levels: 4
    max_iterations: 5
    img_point_cov: 1600       # FAST-LIVO2: 100, per pixel; see visual_config.hpp
    outlier_threshold: 1000
    estimate_exposure: true
    grid_cell_px: 40
    max_map_points: 2000
    max_correction_nis: 2.0   # the camera moves the LiDAR's pose at most this far (dᵀP⁻¹d; 0: off)
    calibration:               # online camera calibration (docs/frontend.md)
      estimate_rotation: true
      estimate_translation: false
      estimate_time_offset: true
      prior_rotation_deg: 1.0    # 1 sigma of sensors.yaml's values
      prior_translation_m: 0.05
      prior_time_offset_ms: 10.0
      trace_period_s: 1.0
      settle_s: 5.0            # held at the prior this long after the IMU initialized
      hold_after_reset: true   # a reset while it is estimated: back to the prior, held
