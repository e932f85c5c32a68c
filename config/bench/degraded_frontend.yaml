# A deliberately weaker front-end for the loop-closure figures (bench/bench_loop.sh): the
# simulator's odometry with the defaults drifts ~2 mm over 320 m, too little for loop closure
# to show anything. A 10 m local map, coarse LiDAR downsampling and two IESKF iterations make
# it drift centimetres (campus_loop: ATE 7.3 cm), like a real LIO on a long loop. Its IMU
# noise stays FAST-LIVO2's per-sample values whatever the rig says (issue 18 made the rig's
# densities the default; with the simulator's true ones this front-end drifts 15.5 cm on
# campus_loop instead), so the loop-closure figures keep their input.
frontend:
  propagation:
    acc_cov: 0.5
    gyr_cov: 0.3
    b_acc_cov: 0.0001
    b_gyr_cov: 0.0001
  voxel_map:
    half_map_size_m: 10.0
    sliding_threshold_m: 2.0
  lio:
    downsample_m: 0.5
    max_iterations: 2
  # The camera as it was when the loop-closure figures were measured (time offset only, from
  # the first image, nothing limited). With issue 19's defaults this weak LiDAR lets the
  # camera rotation estimate run away (facades: 1.1° in 10 s, three resets; docs/frontend.md).
  visual:
    max_correction_nis: 0
    calibration:
      estimate_rotation: false
      settle_s: 0
