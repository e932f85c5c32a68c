#!/usr/bin/env bash
# Loop closure across sessions: a first session maps a short walk; a second walks it again,
# extending the stored map, but is given a WRONG initial pose (0.8 m and 4 degrees off the
# first session's start). Its first loop against a stored loopframe must align it to the
# stored map (report: loop_closure.aligned_to_stored_map), its trajectory must then lie on
# the first session's, and the merged map's held-out PSNR must stay within 1 dB of the
# first session's alone.
# usage: loop_cross_session.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
max_m=0.015
max_deg=0.03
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
# Both sessions walked the same path: once aligned, the second session's trajectory lies on
# the first's (no alignment in the comparison: the offset itself is what is measured). Its
# residual is registration error plus the two sessions' own drift: 4.9 mm / 0.008° measured,
# bounded at 1.5 cm / 0.03° (before, nothing bounded how well the 0.78 m / 4° offset was undone).
"$bin/rmgs-eval" ate --align none --gt "$work/data/sessions/$ses1/trajectory.tum" \
  --est "$work/data/sessions/$ses2/trajectory.tum" > "$work/ate_2_vs_1.txt" ||
  { cat "$work/ate_2_vs_1.txt"; echo "FAIL: rmgs-eval"; exit 1; }
read -r ate_m ate_deg <<< "$(awk '/^translation/ {t = $3} /^rotation/ {r = $3} END {print t, r}' "$work/ate_2_vs_1.txt")"
echo "session 2 against session 1 after the alignment: RMSE $ate_m m, $ate_deg deg (bound $max_m m, $max_deg deg)"
awk -v t="$ate_m" -v r="$ate_deg" -v mt="$max_m" -v mr="$max_deg" 'BEGIN { exit !(t <= mt && r <= mr) }' ||
  { echo "FAIL: the aligned session is off the first"; exit 1; }
stop_server
echo "OK: the second session was aligned to the stored map"
