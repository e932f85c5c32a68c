#!/usr/bin/env bash
# Multi-session maps over loopback: a first session maps a short walk, a second session
# walks it again extending the stored map (it starts at the same place: the first
# session's first pose is its --initial-pose). Checks: the same map id, two sessions,
# keyframes from both (ids continue, so none is overwritten), few new Gaussians (the walk
# is mapped already: the stored map de-duplicates it), the merged map's held-out PSNR not
# below the first's by more than 1 dB, bounds listed, and the second session's trajectory
# starting at its initial pose.
# usage: server_extend.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 8 --out "$work/sim" > "$work/sim.log"
# shellcheck source=server_lib.sh
. "$(dirname "$0")/server_lib.sh"
start_server "$bin" "$work"

upload() {  # upload LOG [extra args]: one session of the walk; prints the map id
  local log=$1
  shift
  "$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
    --sensors "$work/sim/sensors.yaml" --rate max --refine-iters 60 "$@" > "$log" 2>&1 ||
    { tail -20 "$log"; echo "FAIL: upload $*"; exit 1; }
  local last
  last=$(tail -1 "$log")
  [[ "$last" =~ ^session=(ses-[0-9]+)\ map=(map-[0-9]+)\ frames=[0-9]+\ rejected=0$ ]] ||
    { echo "FAIL: last line: $last"; exit 1; }
  echo "${BASH_REMATCH[1]} ${BASH_REMATCH[2]}"
}
field() {  # field MAP N: column N of the map's row in `rmgs-maps list`
  "$bin/rmgs-maps" --server "$addr" list | awk -v m="$1" -v n="$2" '$1 == m { print $n }'
}
psnr() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['psnr_mean'])" "$1"; }

read -r ses1 map <<< "$(upload "$work/upload1.log")"
g1=$(field "$map" 6)
k1=$(field "$map" 7)
p1=$(psnr "$work/data/sessions/$ses1/report.json")
echo "session 1: $ses1 map $map: $g1 Gaussians, $k1 keyframes, PSNR $p1 dB"
pose=$(awk '!/^#/ { print $2, $3, $4, $5, $6, $7, $8; exit }' "$work/data/sessions/$ses1/trajectory.tum")

read -r ses2 map2 <<< "$(upload "$work/upload2.log" --extend-map "$map" --initial-pose "$pose")"
[ "$map2" = "$map" ] || { echo "FAIL: the extension wrote $map2, not $map"; exit 1; }
grep -q "(extended)" "$work/upload2.log" || { echo "FAIL: upload did not extend"; exit 1; }
g2=$(field "$map" 6)
k2=$(field "$map" 7)
sessions=$(field "$map" 5)
p2=$(psnr "$work/data/sessions/$ses2/report.json")
echo "session 2: $ses2 on $map: $g2 Gaussians, $k2 keyframes, $sessions sessions, PSNR $p2 dB"
"$bin/rmgs-maps" --server "$addr" list

[ "$sessions" = 2 ] || { echo "FAIL: $sessions sessions on the map"; exit 1; }
[ "$k2" -gt $((k1 * 3 / 2)) ] || { echo "FAIL: keyframes $k1 -> $k2 (the second walk's are missing)"; exit 1; }
[ "$g2" -ge $((g1 * 9 / 10)) ] || { echo "FAIL: Gaussians dropped from $g1 to $g2"; exit 1; }
[ "$g2" -le $((g1 * 3 / 2)) ] ||
  { echo "FAIL: the same walk grew the map from $g1 to $g2 Gaussians (not de-duplicated)"; exit 1; }
python3 -c "import sys; sys.exit(0 if float(sys.argv[2]) >= float(sys.argv[1]) - 1.0 else 1)" "$p1" "$p2" ||
  { echo "FAIL: merged map PSNR $p2 dB vs $p1 dB for the first session alone"; exit 1; }
"$bin/rmgs-maps" --server "$addr" list | grep "^$map " | grep -q ' \.\. ' ||
  { echo "FAIL: no bounds listed"; exit 1; }
# The second session's trajectory starts at the initial pose it was given.
python3 - "$pose" "$work/data/sessions/$ses2/trajectory.tum" <<'PY' || { echo "FAIL: session 2 not at its initial pose"; exit 1; }
import sys
want = [float(x) for x in sys.argv[1].split()[:3]]
first = next(l for l in open(sys.argv[2]) if not l.startswith('#')).split()
got = [float(x) for x in first[1:4]]
d = sum((a - b) ** 2 for a, b in zip(want, got)) ** 0.5
print(f"session 2 starts {d:.3f} m from its initial pose")
sys.exit(0 if d < 0.05 else 1)
PY

stop_server
echo "OK: map $map extended by $ses2: Gaussians $g1 -> $g2, keyframes $k1 -> $k2, PSNR $p1 -> $p2 dB"
