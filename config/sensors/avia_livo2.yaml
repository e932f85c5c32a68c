# The FAST-LIVO2 dataset rig: Livox Avia + its built-in IMU + a 1280x1024 camera used at
# scale 0.5. Values from FAST-LIVO2's published Avia configuration.
name: fast_livo2_avia
camera:
  enabled: true
  model: pinhole
  width: 640          # 1280 x 0.5
  height: 512         # 1024 x 0.5
  fx: 646.78472       # 1293.56944 x 0.5
  fy: 646.65775
  cx: 313.456795
  cy: 261.399612
  distortion: [-0.076160, 0.123001, -0.00113, 0.000251, 0.0]  # k1 k2 p1 p2 k3
extrinsics:
  # FAST-LIVO2 extrinsic_T (IMU <- LiDAR), identity rotation.
  T_imu_lidar: {translation: [0.04165, 0.02326, -0.0284], rotation_wxyz: [1, 0, 0, 0]}
  # T_imu_lidar * inverse(FAST-LIVO2's Rcl, Pcl), row-major.
  T_imu_camera:
    matrix: [0.00610193, -0.00615449, 0.999962, 0.0673699382,
             -0.999863, 0.0153796, 0.00619598, 0.041241771,
             -0.0154172, -0.999863, -0.0060598, 0.0764216654,
             0, 0, 0, 1]
imu:
  accel_unit: g                 # Livox IMUs report acceleration in g
  rate_hz: 200
  # Continuous densities (Kalibr convention), the filter's IMU noise. FAST-LIVO2's Avia filter
  # values (acc_cov 0.5, gyr_cov 0.3, b_acc_cov = b_gyr_cov = 1e-4) are per-sample variances
  # (they enter its covariance as cov * dt^2); at 200 Hz a density is sqrt(cov / 200).
  gyro_noise_density: 0.0387298       # rad/s/sqrt(Hz): sqrt(0.3 / 200)
  accel_noise_density: 0.05           # m/s^2/sqrt(Hz): sqrt(0.5 / 200)
  gyro_bias_random_walk: 0.000707107  # rad/s^2/sqrt(Hz): sqrt(1e-4 / 200)
  accel_bias_random_walk: 0.000707107 # m/s^3/sqrt(Hz): sqrt(1e-4 / 200)
time_offsets:
  lidar_ns: 0
  camera_ns: 0
lidar:
  blind_range_m: 0.8            # FAST-LIVO2 Avia: blind 0.8 m
