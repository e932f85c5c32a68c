# A deliberately weaker front-end for the loop-closure figures (bench/bench_loop.sh): the
# simulator's odometry with the defaults drifts ~2 mm over 320 m, too little for loop closure
# to show anything. A 10 m local map, coarse LiDAR downsampling and two IESKF iterations make
# it drift centimetres (campus_loop: ATE 7.3 cm), like a real LIO on a long loop.
frontend:
  voxel_map:
    half_map_size_m: 10.0
    sliding_threshold_m: 2.0
  lio:
    downsample_m: 0.5
    max_iterations: 2
