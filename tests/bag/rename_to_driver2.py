#!/usr/bin/python3
"""Copies bag IN to bag OUT (lz4 chunks), renaming livox_ros_driver/CustomMsg connections to
livox_ros_driver2/CustomMsg as Livox ROS Driver 2 names them (same fields, so the same MD5;
the definition text names the driver2 package), for test_bag_python.cpp. Run with Debian's
/usr/bin/python3 (python3-rosbag).
"""
import sys

import rosbag

OLD, NEW = b"livox_ros_driver/", b"livox_ros_driver2/"


def main(src, dst):
    with rosbag.Bag(src) as inp, rosbag.Bag(dst, "w", compression="lz4") as out:
        for topic, raw, t, header in inp.read_messages(raw=True, return_connection_header=True):
            datatype, data, md5, pos, pytype = raw
            if datatype == (OLD + b"CustomMsg").decode():
                datatype = (NEW + b"CustomMsg").decode()
                # Connection header values are bytes as read from the bag.
                header = dict(header)
                header["type"] = datatype.encode()
                header["message_definition"] = header["message_definition"].replace(OLD, NEW)
            out.write(topic, (datatype, data, md5, pos, pytype), t, raw=True,
                      connection_header=header)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
