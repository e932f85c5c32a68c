#!/usr/bin/env bash
# Loop closure across sessions: a first session maps a short walk; a second walks it again,
# extending the stored map, but is given a WRONG initial pose (0.8 m and 4 degrees off the
# first session's start). Its first loop against a stored loopframe must align it to the
# stored map (report: loop_closure.aligned_to_stored_map), and the merged map's held-out
# PSNR must stay within 1 dB of the first session's alone.
# usage: loop_cross_session.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 8 --out "$work/sim" > "$work/sim.log"
# shellcheck source=server_lib.sh
. "$(dirname "$0")/server_lib.sh"
start_server "$bin" "$work"
upload() {  # upload LOG [args]: prints "SESSION MAP"
  local log=$1
  shift
  "$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
    --sensors "$work/sim/sensors.yaml" --rate max --refine-iters 60 "$@" > "$log" 2>&1 ||
    { tail -20 "$log"; echo "FAIL: upload $*"; exit 1; }
  [[ "$(tail -1 "$log")" =~ ^session=(ses-[0-9]+)\ map=(map-[0-9]+)\  ]] ||
    { tail -3 "$log"; echo "FAIL: last line"; exit 1; }
  echo "${BASH_REMATCH[1]} ${BASH_REMATCH[2]}"
}
read -r ses1 map <<< "$(upload "$work/upload1.log")"
# The first session's first pose, moved 0.8 m sideways and turned 4 degrees about z.
pose=$(python3 - "$work/data/sessions/$ses1/trajectory.tum" <<'PY'
import math, sys
line = next(l for l in open(sys.argv[1]) if not l.startswith('#')).split()
tx, ty, tz, qx, qy, qz, qw = map(float, line[1:8])
a = math.radians(4) / 2
dz = (0.0, 0.0, math.sin(a), math.cos(a))  # x y z w
# q' = dz * q
x = dz[3] * qx + dz[0] * qw + dz[1] * qz - dz[2] * qy
y = dz[3] * qy - dz[0] * qz + dz[1] * qw + dz[2] * qx
z = dz[3] * qz + dz[0] * qy - dz[1] * qx + dz[2] * qw
w = dz[3] * qw - dz[0] * qx - dz[1] * qy - dz[2] * qz
print(tx + 0.5, ty + 0.6, tz, x, y, z, w)
PY
)
read -r ses2 map2 <<< "$(upload "$work/upload2.log" --extend-map "$map" --initial-pose "$pose")"
[ "$map2" = "$map" ] || { echo "FAIL: extended $map2, not $map"; exit 1; }
python3 - "$work/data/sessions/$ses1/report.json" "$work/data/sessions/$ses2/report.json" <<'PY'
import json, sys
r1, r2 = (json.load(open(p)) for p in sys.argv[1:3])
lc = r2["loop_closure"]
print(f"session 1 PSNR {r1['psnr_mean']:.2f} dB; merged map after session 2 {r2['psnr_mean']:.2f} dB")
print(f"session 2 loop closure: {lc['candidates_tried']} candidates tried, {lc['accepted']} accepted, "
      f"rejections {lc['rejections']}, aligned to the stored map: {lc['aligned_to_stored_map']}")
for l in lc["loops"]:
    print(f"  loop {l['from']} -> {l['to']}: moved {l['correction_m']:.3f} m / {l['correction_deg']:.2f} deg"
          f"{' (stored map)' if l['to_stored_map'] else ''}")
if not lc["aligned_to_stored_map"]:
    sys.exit("FAIL: the second session was not aligned to the stored map")
if r2["psnr_mean"] < r1["psnr_mean"] - 1.0:
    sys.exit("FAIL: merged map PSNR more than 1 dB below the single session's")
PY
stop_server
echo "OK: the second session was aligned to the stored map"
