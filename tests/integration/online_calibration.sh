#!/usr/bin/env bash
# The online camera time offset on a rig whose sensors.yaml is wrong: the simulator makes
# the images 5 ms late (`--realism typical --realism-only camera_time_offset`) while
# sensors.yaml says 0. rmgs-odometry's calibration trace (CSV), read by Python's csv module
# through bench/calibration_error.py against the manifest's truth, must end within the bound;
# with the estimation off the same check must fail (the data really is miscalibrated). The
# trace must also hold sensors.yaml's offset while the filter settles
# (frontend.visual.calibration.settle_s, 5 s after the IMU initialized).
# usage: online_calibration.sh BIN_DIR SOURCE_DIR WORK_DIR [MAX_ERROR_MS]
set -euo pipefail
bin=$1
src=$2
work=$3
max_ms=${4:-1.0}
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 20 --realism typical \
  --realism-only camera_time_offset --out "$work" > "$work/sim.log" 2>&1
printf 'frontend:\n  visual:\n    calibration:\n      estimate_time_offset: false\n' > "$work/off.yaml"
check() {  # check NAME [rmgs-odometry options]: prints the final time offset error, ms
  local name=$1; shift
  "$bin/rmgs-odometry" "$work/small_loop.bag" --dataset "$work/dataset.yaml" \
    --sensors "$work/sensors.yaml" --out "$work/est_$name.tum" --log-level warn \
    --calibration-out "$work/calib_$name.csv" "$@" > "$work/odometry_$name.log" 2>&1
  python3 "$src/bench/calibration_error.py" "$work/manifest.json" "$work/calib_$name.csv" |
    awk '{ print $2 }'
}
on=$(check on)
off=$(check off --config "$work/off.yaml")
python3 - "$work/calib_on.csv" <<'PY' || { echo "FAIL: the offset moved while settling"; exit 1; }
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
t0 = float(rows[0]["t_s"])  # the first applied image, after the IMU initialized
early = [r for r in rows if float(r["t_s"]) < t0 + 4.0]
moved = [r for r in early if abs(float(r["time_offset_ms"])) > 0]
print(f"{len(early)} trace rows in the first 4 s, {len(moved)} moved")
sys.exit(1 if not early or moved else 0)
PY
echo "time offset error: estimated $on ms, not estimated $off ms (bound $max_ms ms)"
awk -v e="$on" -v m="$max_ms" 'BEGIN { exit !(e < m && e > -m) }' ||
  { echo "FAIL: the estimated offset is $on ms off"; exit 1; }
awk -v e="$off" -v m="$max_ms" 'BEGIN { exit !(e >= m || e <= -m) }' ||
  { echo "FAIL: without estimation the offset is already within the bound: the test proves nothing"; exit 1; }
