#!/usr/bin/env bash
# rmgs-server end to end over loopback: start it on a free port with a bearer token,
# stream a short simulated walk with rmgs-upload, check the report's last line, list and
# export the stored map with rmgs-maps, check that a call without the token is refused,
# then SIGTERM: the server exits 0.
# usage: server_upload.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 8 --out "$work/sim" > "$work/sim.log"
echo "integration-token" > "$work/token"
source "$(dirname "$0")/server_lib.sh"
start_server "$bin" "$work" --token-file "$work/token"
echo "server at $addr"

"$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
  --sensors "$work/sim/sensors.yaml" --rate max --refine-iters 10 --token-file "$work/token" \
  > "$work/upload.log" 2>&1 || { tail -20 "$work/upload.log"; echo "FAIL: upload"; exit 1; }
last=$(tail -1 "$work/upload.log")
echo "upload: $last"
[[ "$last" =~ ^session=ses-[0-9]+\ map=(map-[0-9]+)\ frames=([0-9]+)\ rejected=0$ ]] ||
  { echo "FAIL: last line: $last"; exit 1; }
map=${BASH_REMATCH[1]}
frames=${BASH_REMATCH[2]}
[ "$frames" -ge 50 ] || { echo "FAIL: only $frames frames"; exit 1; }

"$bin/rmgs-maps" --server "$addr" --token-file "$work/token" list > "$work/list.log"
grep -q "^$map " "$work/list.log" || { cat "$work/list.log"; echo "FAIL: $map not listed"; exit 1; }
"$bin/rmgs-maps" --server "$addr" --token-file "$work/token" export "$map" --format ply \
  --out "$work/map.ply" > /dev/null
head -c 3 "$work/map.ply" | grep -q ply || { echo "FAIL: export is not a PLY"; exit 1; }
"$bin/rmgs-maps" --server "$addr" --token-file "$work/token" export "$map" --format tum \
  --out "$work/map.tum" > /dev/null
[ "$(grep -vc '^#' "$work/map.tum")" -ge 10 ] || { echo "FAIL: TUM export too short"; exit 1; }

if "$bin/rmgs-maps" --server "$addr" list > "$work/noauth.log" 2>&1; then
  echo "FAIL: a call without the token was accepted"; exit 1
fi
grep -q UNAUTHENTICATED "$work/noauth.log" || { cat "$work/noauth.log"; echo "FAIL: not UNAUTHENTICATED"; exit 1; }

stop_server
echo "OK: upload, list, export, auth and graceful shutdown"
