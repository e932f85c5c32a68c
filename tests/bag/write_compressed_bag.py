#!/usr/bin/python3
"""Writes a bag as ROS's own Python rosbag writes a recording, for test_bag_python.cpp:
chunks compressed with the given method (bz2, lz4 or none) and kept small, so that the
messages span many chunks; an Ouster-style PointCloud2 (uint32 `t` in ns relative to the
header stamp, padding bytes between fields, an organized 2-row cloud with zero points for
missing returns), an IMU at 100 Hz, and PNG images in the CompressedImage format string that
image_transport's compressed plugin writes ("bgr8; png compressed bgr8").
Usage: write_compressed_bag.py PATH bz2|lz4|none. Run with Debian's /usr/bin/python3.
"""
import struct
import sys
import zlib

import rosbag
import rospy
from sensor_msgs.msg import CompressedImage, Imu, PointCloud2, PointField

T0 = 1700000000


def png(width, height, value):
    """A valid 8-bit RGB PNG of one colour (zlib + CRCs by hand, no imaging library)."""
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff))
    rows = b"".join(b"\x00" + bytes([value, 255 - value, 7]) * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" +
            chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def ouster_cloud(k):
    """Ouster's point layout: x y z (pad) intensity t reflectivity ring (pad) ..."""
    cloud = PointCloud2()
    cloud.header.stamp = rospy.Time(T0, 100000000 * k)
    cloud.header.frame_id = "os_sensor"
    cloud.height, cloud.width = 2, 8
    cloud.fields = [PointField("x", 0, PointField.FLOAT32, 1),
                    PointField("y", 4, PointField.FLOAT32, 1),
                    PointField("z", 8, PointField.FLOAT32, 1),
                    PointField("intensity", 16, PointField.FLOAT32, 1),
                    PointField("t", 20, PointField.UINT32, 1),
                    PointField("reflectivity", 24, PointField.UINT16, 1),
                    PointField("ring", 26, PointField.UINT16, 1)]
    cloud.point_step = 48
    cloud.row_step = 48 * cloud.width
    data = b""
    for row in range(cloud.height):
        for col in range(cloud.width):
            x, y, z = (0.0, 0.0, 0.0) if col == 3 else (2.0 + col, 0.5 * row, -0.25)
            data += struct.pack("<fff4xfIHH20x", x, y, z, 10.0 * col, 1000000 * col, 7, row)
    cloud.data = data
    cloud.is_dense = True
    return cloud


def main(path, compression):
    with rosbag.Bag(path, "w", compression=compression, chunk_threshold=4096) as bag:
        for k in range(10):
            cloud = ouster_cloud(k)
            bag.write("/os_cloud_node/points", cloud, cloud.header.stamp)
            img = CompressedImage()
            img.header.stamp = rospy.Time(T0, 100000000 * k + 50000000)
            img.format = "bgr8; png compressed bgr8"
            img.data = png(16, 12, 20 * k)
            bag.write("/camera/image_raw/compressed", img, img.header.stamp)
            for j in range(10):
                imu = Imu()
                imu.header.stamp = rospy.Time(T0, 100000000 * k + 10000000 * j)
                imu.linear_acceleration.z = 9.81
                imu.angular_velocity.x = 0.001 * (10 * k + j)
                bag.write("/os_cloud_node/imu", imu, imu.header.stamp)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
