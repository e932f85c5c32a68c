# Bags written by our simulator (client/sim, rmgs-sim): the same topics, types and accel unit
# as FAST-LIVO2's Avia recordings, so both go through one reader configuration.
# Schema: client/bag/dataset_config.hpp. A missing section means the sensor is absent.
name: sim
lidar:
  topic: /livox/lidar                # written as livox_ros_driver/CustomMsg
  type: livox_ros_driver/CustomMsg
  time_field: auto                   # PointCloud2 only (unused here)
  time_unit: auto                    # PointCloud2 only (unused here)
imu:
  topic: /livox/imu
  type: sensor_msgs/Imu
  accel_unit: g                      # as Livox: the writer rescales m/s² samples to g
camera:
  topic: /left_camera/image/compressed  # JPEG (or PNG) bytes as CompressedImage
  type: sensor_msgs/CompressedImage
