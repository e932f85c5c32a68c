# rmgs-map --config: every key of the mapping back-end with its default (a missing key keeps
# the default; an unknown key or out-of-range value is an error naming it). A `frontend:`
# section (config/frontend.yaml) may be added to the same file.
mapping:
  train_scale: 0.5            # keyframe images for training / evaluation: 640x512 -> 320x256
  drop_uncolored: true        # points no camera saw (or from held-out images) are not mapped
  init_variant: full          # full | no_ffm | no_pca | points (paper Table III)
  keyframes:
    keyframe_gap: 5           # every 5th front-end frame (2 Hz at 10 Hz images)
    loopframe_translation_m: 1.0
    loopframe_rotation_deg: 15.0
  voxel_pca:
    voxel_size_m: 0.5         # FAST-LIVO2 Avia voxel_size
    max_depth: 2              # FAST-LIVO2 max_layer
    min_points: 5             # FAST-LIVO2 layer_init_points
    tau_p_m2: 0.0025          # planar: smallest eigenvalue below
    tau_l: 10.0               # linear: largest / smallest eigenvalue above
    reliability_max_trace: 0.01
    eigen_floor_m2: 1.0e-6
  init:
    initial_opacity: 0.5
    beta_min: 0.5
    beta_max: 1.0
    sh_degree: 0
    min_scale_m: 0.001
    max_scale_m: 2.0
    model_sh_dc: false
  insertion:
    radius_m: 0.1             # a new Gaussian closer than this to a mapped one is dropped
    far_distance_m: 30.0      # beyond this from its camera, far_radius_m applies
    far_radius_m: 0.2
  sky:
    enabled: true             # Gaussians on a far shell where the LiDAR saw nothing
    radius_m: 500.0
    stride_px: 4
    clear_radius_px: 6
    opacity: 0.9
    size_factor: 0.75
  actor:
    trainable_segments: 2     # K: only the newest K segments are optimized
    prune_every: 100
    prune_opacity: 0.005
    max_prune_ratio: 0.1
    seed: 0
    views:
      recent_segments: 2
      recent_views: 2
      history_views: 1
  ffm:
    model: ""                 # ONNX model path; empty = no model (the "w/o FFM" variant)
render:
  backend: auto               # auto | cpu | cuda
  deterministic: false
  loss:
    lambda_rgb: 0.8
    lambda_ssim: 0.2
    lambda_depth: 0.1
    support_alpha: 0.5
    erode_radius_px: 2
  adam:
    lr_means: 1.6e-4
    lr_log_scales: 5.0e-3
    lr_rotations: 1.0e-3
    lr_opacity: 5.0e-2
    lr_sh_dc: 2.5e-3
    lr_sh_rest: 1.25e-4
  background: [0, 0, 0]
tracking:                     # tracking first (docs/service.md): mapping yields to the front-end
  mapping_nice: 10            # niceness added to the optimizer and loop-closure threads
  mapper_nice: 0              # ... to the mapper's (niced, it holds tracking up: service.md)
  mapping_threads: 1          # threads for each mapping thread's parallel loops (0: all cores)
  shed: true                  # shed mapping work when a live stream's front-end falls behind
  shed_above_ms: 40           # a pose later than this after its data raises the shed level
  calm_below_ms: 25           # calm_frames poses in a row faster than this lower it
  calm_frames: 20
  max_level: 3                # level L: optimizer runs 1/(L+1) of the time, keyframe gap x (L+1)
