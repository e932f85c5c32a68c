#!/usr/bin/env python3
"""The online camera calibration's error against the simulator's truth.

usage: bench/calibration_error.py MANIFEST.json CALIB.csv [--at S]
MANIFEST.json: rmgs-sim's manifest (realism.truth.calibration); CALIB.csv: rmgs-odometry
--calibration-out. Prints the rotation error (deg, of the estimated T_imu_camera against the
true one) and the time offset error (ms, estimate minus the sensors.yaml value that makes
the data exact), at S seconds after the first sample (default: the last sample), as
"rotation_deg time_ms". Without realism in the manifest (the ideal profile) the truth is
the sensors.yaml beside it, with a zero time offset. Standard library only.
"""
import csv
import json
import math
import os
import re
import sys


def rotation(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def angle_deg(a, b):
    """The angle of aᵀb, degrees."""
    trace = sum(a[k][i] * b[k][i] for i in range(3) for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1) / 2))))


def nominal_camera_rotation(sensors_yaml):
    """T_imu_camera's rotation_wxyz in a sensors.yaml (the simulator writes it inline)."""
    text = open(sensors_yaml).read()
    m = re.search(r"T_imu_camera:\s*\n(?:\s+\w+:.*\n)*?\s+rotation_wxyz:\s*\[([^\]]*)\]", text)
    if not m:
        sys.exit(f"calibration_error.py: no T_imu_camera rotation_wxyz in {sensors_yaml}")
    return [float(v) for v in m.group(1).split(",")]


def main(argv):
    if len(argv) not in (3, 5) or (len(argv) == 5 and argv[3] != "--at"):
        sys.exit(__doc__)
    manifest = json.load(open(argv[1]))
    if "realism" in manifest:
        truth = manifest["realism"]["truth"]["calibration"]
        true_R = rotation(*truth["T_imu_camera"]["rotation_wxyz"])
        true_offset_ms = truth["yaml_camera_time_offset_ns"] * 1e-6
    else:
        sensors = os.path.join(os.path.dirname(os.path.abspath(argv[1])), "sensors.yaml")
        true_R = rotation(*nominal_camera_rotation(sensors))
        true_offset_ms = 0.0
    rows = list(csv.DictReader(open(argv[2])))
    if not rows:
        sys.exit(f"calibration_error.py: {argv[2]} has no samples")
    row = rows[-1]
    if len(argv) == 5:
        t0 = float(rows[0]["t_s"])
        due = [r for r in rows if float(r["t_s"]) - t0 <= float(argv[4])]
        row = due[-1] if due else rows[0]
    est_R = rotation(float(row["qw"]), float(row["qx"]), float(row["qy"]), float(row["qz"]))
    print(f"{angle_deg(est_R, true_R):.3f} {float(row['time_offset_ms']) - true_offset_ms:.2f}")


if __name__ == "__main__":
    main(sys.argv)
