#!/usr/bin/env bash
# kill -9 of rmgs-server mid-session, then a restart on the same data dir: the store opens,
# the map up to the last checkpoint is listed and exports as a non-empty PLY.
# usage: server_crash.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 14 --out "$work/sim" > "$work/sim.log"
start_server() {  # start_server LOG: sets pid and addr
  "$bin/rmgs-server" --grpc-port 0 --http-port 0 --data-dir "$work/data" > "$1" 2>&1 &
  pid=$!
  for _ in $(seq 1 100); do
    grep -q '^listening grpc=' "$1" && break
    kill -0 $pid 2>/dev/null || { cat "$1"; echo "FAIL: server exited"; exit 1; }
    sleep 0.1
  done
  addr=$(sed -n 's/^listening grpc=//p' "$1")
}
start_server "$work/server1.log"
trap 'kill -9 $pid 2>/dev/null || true; kill -9 $upload 2>/dev/null || true' EXIT
# Paced at the recorded rate, so the session is mid-way when the server dies.
"$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
  --sensors "$work/sim/sensors.yaml" --rate 1 > "$work/upload.log" 2>&1 &
upload=$!
# Columns of rmgs-maps list: map, name, updated (date time), sessions, gaussians, ...
stored() {
  "$bin/rmgs-maps" --server "$addr" list 2>/dev/null | grep '^map-1 ' |
    sed -E 's/.* [0-9]{2}:[0-9]{2}:[0-9]{2} +[0-9]+ +([0-9]+) .*/\1/'
}
# Kill once the first checkpoint is in the store (the session still running), at most 60 s.
for _ in $(seq 1 120); do
  n=$(stored || true)
  [ -n "$n" ] && [ "$n" -gt 0 ] && break
  kill -0 $upload 2>/dev/null || { tail -5 "$work/upload.log"; echo "FAIL: upload ended before a checkpoint"; exit 1; }
  sleep 0.5
done
[ -n "${n:-}" ] && [ "$n" -gt 0 ] || { echo "FAIL: no checkpoint within 60 s"; exit 1; }
kill -9 $pid
wait $pid 2>/dev/null || true
wait $upload 2>/dev/null && { echo "FAIL: the upload did not notice the server dying"; exit 1; }
echo "server killed mid-session; upload ended with: $(tail -1 "$work/upload.log")"

start_server "$work/server2.log"
"$bin/rmgs-maps" --server "$addr" list > "$work/list.log"
cat "$work/list.log"
gaussians=$(stored)
[ -n "$gaussians" ] || { echo "FAIL: map-1 not listed after the restart"; exit 1; }
[ "$gaussians" -ge "$n" ] || { echo "FAIL: $gaussians Gaussians after the restart, $n checkpointed before"; exit 1; }
"$bin/rmgs-maps" --server "$addr" export map-1 --format ply --out "$work/map.ply" > /dev/null
n=$(grep -a -m1 '^element vertex' "$work/map.ply" | awk '{print $3}')
[ "$n" = "$gaussians" ] || { echo "FAIL: exported $n Gaussians, listed $gaussians"; exit 1; }
kill -TERM $pid
wait $pid
trap - EXIT
echo "OK: after kill -9 the store reopened with $gaussians checkpointed Gaussians, exported"
