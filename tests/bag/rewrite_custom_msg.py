#!/usr/bin/python3
"""Copies the CustomMsg messages of bag IN to bag OUT with timebase set to 0 and the header
stamp moved 1 ms later, for test_bag_python.cpp: a CustomMsg written by python rosbag (its
own connection header, class generated from our definition text) with the header-stamp
fallback. Run with Debian's /usr/bin/python3 (python3-rosbag).
"""
import sys

import rosbag
import rospy


def main(src, dst):
    with rosbag.Bag(src) as inp, rosbag.Bag(dst, "w") as out:
        for topic, msg, t in inp.read_messages():
            if msg._type != "livox_ros_driver/CustomMsg":
                continue
            msg.header.stamp = msg.header.stamp + rospy.Duration(0, 1000000)
            msg.timebase = 0
            out.write(topic, msg, t)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
