#!/usr/bin/python3
"""Writes a bag with message layouts our C++ writer never produces, for test_bag_python.cpp:
PointCloud2 (Velodyne-style float32 `time` in seconds relative to the header stamp, one NaN
point, recorded 200 ms after its stamp), a padded mono8 sensor_msgs/Image (step > width),
and an IMU. Run with Debian's
/usr/bin/python3 (python3-rosbag, python3-sensor-msgs).
"""
import struct
import sys

import rosbag
import rospy
from sensor_msgs.msg import Image, Imu, PointCloud2, PointField


def main(path):
    stamp = rospy.Time(1700000000, 500000000)
    cloud = PointCloud2()
    cloud.header.stamp = stamp
    cloud.header.frame_id = "velodyne"
    cloud.height = 1
    cloud.width = 4
    cloud.fields = [PointField("x", 0, PointField.FLOAT32, 1),
                    PointField("y", 4, PointField.FLOAT32, 1),
                    PointField("z", 8, PointField.FLOAT32, 1),
                    PointField("intensity", 12, PointField.FLOAT32, 1),
                    PointField("ring", 16, PointField.UINT16, 1),
                    PointField("time", 18, PointField.FLOAT32, 1)]
    cloud.point_step = 22
    cloud.row_step = 22 * 4
    pts = [(1.0, 2.0, 3.0, 10.0, 5, -0.05), (float("nan"), 0.0, 0.0, 0.0, 0, 0.0),
           (4.0, 5.0, 6.0, 20.0, 7, 0.0), (7.0, 8.0, 9.0, 30.0, 15, 0.05)]
    cloud.data = b"".join(struct.pack("<ffffHf", *p) for p in pts)
    cloud.is_dense = False

    img = Image()
    img.header.stamp = rospy.Time(1700000000, 600000000)
    img.width, img.height, img.encoding, img.step = 3, 2, "mono8", 4
    img.data = bytes([1, 2, 3, 0, 4, 5, 6, 0])

    imu = Imu()
    imu.header.stamp = rospy.Time(1700000000, 400000000)
    imu.linear_acceleration.z = 9.81

    # The cloud is recorded late (as a recorder writes a scan when it ends): after the
    # image in the file, before it by stamp. The reader must hand them out by stamp.
    with rosbag.Bag(path, "w") as bag:
        bag.write("/imu", imu, imu.header.stamp)
        bag.write("/image", img, img.header.stamp)
        bag.write("/points", cloud, rospy.Time(1700000000, 700000000))


if __name__ == "__main__":
    main(sys.argv[1])
