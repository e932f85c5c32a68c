#!/usr/bin/python3
"""Opens a bag written by rmgs-sim with ROS's own Python rosbag (Debian python3-rosbag) and
checks it is a FAST-LIVO2-compatible dataset: exact topic names, types and MD5 sums, and
messages that deserialize with the definitions stored in the bag.

usage: check_sim_bag.py BAG   (exit 0 on success, 1 with a reason on the first mismatch)
"""
import math
import sys

import rosbag

EXPECTED = {
    "/livox/lidar": ("livox_ros_driver/CustomMsg", "e4d6829bdfe657cb6c21a746c86b21a6"),
    "/livox/imu": ("sensor_msgs/Imu", "6a62c6daae103f4ff57a132d6f95cec2"),
    "/left_camera/image/compressed": ("sensor_msgs/CompressedImage",
                                      "8f7a12909da2c9d3332d540a0977563f"),
}


def fail(msg):
    print("check_sim_bag: FAIL: " + msg)
    sys.exit(1)


def main(path):
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info()
        for topic, (typ, md5) in EXPECTED.items():
            if topic not in info.topics:
                fail("topic %s missing; bag has %s" % (topic, sorted(info.topics)))
            got = info.topics[topic].msg_type
            if got != typ:
                fail("%s has type %s, expected %s" % (topic, got, typ))
            if info.msg_types[typ] != md5:
                fail("%s MD5 %s, expected %s" % (typ, info.msg_types[typ], md5))
            print("%-32s %-28s %s %6d msgs" % (topic, typ, md5, info.topics[topic].message_count))

        scans = imus = images = 0
        for topic, msg, _ in bag.read_messages(topics=list(EXPECTED)):
            if topic == "/livox/lidar":
                scans += 1
                if msg.point_num != len(msg.points) or msg.point_num < 1000:
                    fail("CustomMsg point_num %d, %d points" % (msg.point_num, len(msg.points)))
                if msg.timebase <= 0:
                    fail("CustomMsg timebase %d" % msg.timebase)
                last = max(p.offset_time for p in msg.points)
                if not 0 < last <= 100_000_000:
                    fail("CustomMsg offset_time span %d ns" % last)
            elif topic == "/livox/imu":
                a = msg.linear_acceleration
                norm = math.sqrt(a.x * a.x + a.y * a.y + a.z * a.z)
                if imus == 0 and not 0.9 < norm < 1.1:
                    fail("first IMU |a| = %.3f, expected about 1 g at rest" % norm)
                imus += 1
            else:
                if "jpeg" not in msg.format or msg.data[:2] != b"\xff\xd8":
                    fail("CompressedImage format '%s' is not JPEG" % msg.format)
                images += 1
        if min(scans, imus, images) == 0:
            fail("no messages: %d scans, %d imu, %d images" % (scans, imus, images))
        print("check_sim_bag: OK (%d scans, %d imu samples, %d images deserialized)"
              % (scans, imus, images))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    main(sys.argv[1])
