#!/usr/bin/env bash
# The viewer of rmgs-server end to end over loopback (issue 8): a simulated walk streamed
# live with rmgs-upload while rmgs-viewer-probe watches the default target over the
# WebSocket (tiles decoded and acked, trajectory, status with the tile latency); then the
# finished session's stored map; the JSON API with and without the token.
# usage: viewer_live.sh BIN_DIR WORK_DIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/server_lib.sh"
"$bin/rmgs-sim" --preset small_loop --duration 14 --out "$work/sim" > "$work/sim.log"
echo "viewer-token" > "$work/token"
start_server "$bin" "$work" --token-file "$work/token"
[ -n "$http_addr" ] || { cat "$work/server.log"; echo "FAIL: no listening http= line"; exit 1; }
echo "server at grpc=$addr http=$http_addr"

code=$(curl -s -o /dev/null -w '%{http_code}' "http://$http_addr/api/v1/sessions")
[ "$code" = 401 ] || { echo "FAIL: the API without the token answered $code"; exit 1; }

"$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
  --sensors "$work/sim/sensors.yaml" --rate 1 --refine-iters 10 --token-file "$work/token" \
  > "$work/upload.log" 2>&1 &
upload=$!
# Until the session exists, the default is nothing to show: wait for it.
for _ in $(seq 1 100); do
  curl -s "http://$http_addr/api/v1/default?token=viewer-token" | grep -q '"session"' && break
  sleep 0.1
done
"$bin/rmgs-viewer-probe" --addr "$http_addr" --token viewer-token --seconds 10 > "$work/probe_live.log"
cat "$work/probe_live.log"
wait $upload || { tail -20 "$work/upload.log"; echo "FAIL: upload"; exit 1; }

field() { sed -n "s/.* $2=\([0-9.]*\).*/\1/p" "$1"; }
live=$work/probe_live.log
[ "$(field "$live" live)" = 1 ] || { echo "FAIL: not subscribed to a live session"; exit 1; }
[ "$(field "$live" tiles)" -ge 1 ] || { echo "FAIL: no tiles while live"; exit 1; }
[ "$(field "$live" gaussians)" -ge 100 ] || { echo "FAIL: too few Gaussians while live"; exit 1; }
[ "$(field "$live" keyframes)" -ge 2 ] || { echo "FAIL: no keyframe trajectory"; exit 1; }
[ "$(field "$live" current_pose)" = 1 ] || { echo "FAIL: no current pose"; exit 1; }
[ "$(field "$live" max_version)" -ge 2 ] || { echo "FAIL: no tile changed while live"; exit 1; }
[ "$(field "$live" latency_count)" -ge 1 ] || { echo "FAIL: no tile latency reported"; exit 1; }

# Finished: the default is the stored map now.
curl -s "http://$http_addr/api/v1/default?token=viewer-token" > "$work/default.json"
grep -q '"map"' "$work/default.json" || { cat "$work/default.json"; echo "FAIL: default is not the map"; exit 1; }
curl -s -H "Authorization: Bearer viewer-token" "http://$http_addr/api/v1/sessions" > "$work/sessions.json"
grep -q '"live":false' "$work/sessions.json" || { cat "$work/sessions.json"; echo "FAIL: session still live"; exit 1; }
"$bin/rmgs-viewer-probe" --addr "$http_addr" --token viewer-token --seconds 3 > "$work/probe_stored.log"
cat "$work/probe_stored.log"
stored=$work/probe_stored.log
[ "$(field "$stored" live)" = 0 ] || { echo "FAIL: the stored map is live"; exit 1; }
[ "$(field "$stored" gaussians)" -ge 100 ] || { echo "FAIL: stored map without Gaussians"; exit 1; }

stop_server
echo "OK: live tiles, trajectory, latency $(field "$live" latency_p50_ms) ms p50; stored map; API auth"
