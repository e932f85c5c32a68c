# rmgs-map --config for indoor RGB-D recordings converted by `rmgs-bag from-rgbd` (dense
# depth back-projected as the point cloud, given poses). Only what differs from the
# defaults (config/mapping.yaml, config/frontend.yaml):
frontend:
  lio:
    downsample_m: 0.01        # a room at 1-4 m: 1 cm points (0.1 m suits outdoor LiDAR)
mapping:
  keyframes:
    keyframe_gap: 1           # a few frames only: every training frame is a keyframe
  insertion:
    radius_m: 0.01            # matches the downsample
  sky:
    enabled: false            # indoors, pixels without depth are holes, not sky
