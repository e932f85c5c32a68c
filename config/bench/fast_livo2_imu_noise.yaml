# The IMU noise the front-end used before it took the rig's densities (issue 18): FAST-LIVO2's
# Avia filter values as per-sample variances, overriding whatever sensors.yaml says. With
# bench/bench_odometry.sh --config, the rows that compare the simulator's true densities with
# them (docs/benchmarks.md, "IMU noise from the rig").
frontend:
  propagation:
    acc_cov: 0.5       # (m/s²)², FAST-LIVO2 Avia imu/acc_cov
    gyr_cov: 0.3       # (rad/s)², FAST-LIVO2 Avia imu/gyr_cov
    b_acc_cov: 0.0001  # FAST-LIVO2 Avia (its set_acc_bias_cov)
    b_gyr_cov: 0.0001  # FAST-LIVO2 Avia (its set_gyr_bias_cov)
