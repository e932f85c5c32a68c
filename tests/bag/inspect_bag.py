#!/usr/bin/python3
"""Prints what python rosbag sees in a bag, one line per fact, for test_bag_python.cpp.

Run with Debian's /usr/bin/python3 (python3-rosbag). For every connection it also rebuilds
the message class from the stored definition text (as rosbag does) and prints that class's
MD5, so the test checks that our definition text reproduces the declared MD5 (genmsg).
"""
import sys

import genpy.dynamic
import rosbag


def main(path):
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info()
        for topic in sorted(info.topics):
            t = info.topics[topic]
            print("topic %s %s %d" % (topic, t.msg_type, t.message_count))
        for c in sorted(bag._connections.values(), key=lambda c: c.topic):
            classes = genpy.dynamic.generate_dynamic(c.datatype, c.msg_def)
            print("md5 %s %s %s %s" % (c.topic, c.datatype, c.md5sum, classes[c.datatype]._md5sum))
        for topic, msg, _ in bag.read_messages():
            kind = msg._type
            if kind == "livox_ros_driver/CustomMsg":
                p = msg.points[-1] if msg.points else None
                print("custom %s %d %d %d %d" % (topic, msg.timebase, msg.point_num, len(msg.points),
                                                 msg.header.stamp.to_nsec()))
                if p is not None:
                    print("point %d %.3f %.3f %.3f %d %d %d" % (p.offset_time, p.x, p.y, p.z,
                                                               p.reflectivity, p.tag, p.line))
            elif kind == "sensor_msgs/Imu":
                a = msg.linear_acceleration
                print("imu %s %d %.6f %.6f %.6f" % (topic, msg.header.stamp.to_nsec(), a.x, a.y, a.z))
            elif kind == "sensor_msgs/CompressedImage":
                print("compressed %s %d %s %d" % (topic, msg.header.stamp.to_nsec(), msg.format,
                                                  len(msg.data)))
            elif kind == "sensor_msgs/Image":
                print("image %s %d %s %dx%d" % (topic, msg.header.stamp.to_nsec(), msg.encoding,
                                                msg.width, msg.height))


if __name__ == "__main__":
    main(sys.argv[1])
