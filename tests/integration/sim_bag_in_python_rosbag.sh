#!/usr/bin/env bash
# Generates a short small_loop with rmgs-sim and opens it with ROS's Python rosbag.
# usage: sim_bag_in_python_rosbag.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
if ! /usr/bin/python3 -c "import rosbag" 2>/dev/null; then
  echo "SKIP: /usr/bin/python3 cannot import rosbag (Debian python3-rosbag)"
  exit 77
fi
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 4 --out "$work"
for f in small_loop.bag groundtruth.tum sensors.yaml held_out.txt manifest.json dataset.yaml; do
  [ -s "$work/$f" ] || { echo "FAIL: $work/$f missing or empty"; exit 1; }
done
/usr/bin/python3 "$(dirname "$0")/check_sim_bag.py" "$work/small_loop.bag"
"$bin/rmgs-bag" info "$work/small_loop.bag" --dataset "$work/dataset.yaml" --check
