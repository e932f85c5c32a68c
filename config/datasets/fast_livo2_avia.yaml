# FAST-LIVO2 Avia recordings (hku-mars/FAST-LIVO2): which bag topics carry which sensor.
# Schema: client/bag/dataset_config.hpp. A missing section means the sensor is absent.
name: fast_livo2_avia
lidar:
  topic: /livox/lidar                # Livox Avia point clouds
  type: livox_ros_driver/CustomMsg   # MD5 e4d6829bdfe657cb6c21a746c86b21a6 (PAPER.md, Front-end)
  time_field: auto                   # PointCloud2 only; CustomMsg carries offset_time (ns)
  time_unit: auto                    # PointCloud2 only: auto | s | ms | us | ns
imu:
  topic: /livox/imu                  # the Avia's built-in IMU (BMI088), about 200 Hz
  type: sensor_msgs/Imu
  accel_unit: g                      # Livox IMUs report linear_acceleration in g (PAPER.md)
camera:
  topic: /left_camera/image/compressed  # 1280x1024 JPEG (PAPER.md, Front-end)
  type: sensor_msgs/CompressedImage
