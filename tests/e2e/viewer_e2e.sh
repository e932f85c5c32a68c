#!/usr/bin/env bash
# The browser viewer end to end (issue 8): rmgs-server on loopback with the built web app,
# a short simulated walk streamed live with rmgs-upload, the page opened in Debian's
# headless Chromium (playwright-core, SwiftShader WebGL2). Live: tiles arrive, the canvas
# shows the map, the server reports the tile latency of the page's acks. Then the stored
# map: screenshot, pixel checks and the frame rate. Screenshots go to WORK_DIR.
# usage: viewer_e2e.sh BIN_DIR WORK_DIR WEB_DIR
# Exit 77 (skipped) only when Chromium or web/node_modules are missing; any other problem fails.
set -euo pipefail
bin=$1
work=$2
web=$(cd "$3" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
chromium=${RMGS_CHROMIUM:-$(command -v chromium || true)}
[ -n "$chromium" ] && [ -x "$chromium" ] || { echo "SKIP: no chromium (apt install chromium)"; exit 77; }
[ -d "$web/node_modules/playwright-core" ] || { echo "SKIP: no $web/node_modules (npm ci in web/)"; exit 77; }
command -v node > /dev/null || { echo "FAIL: chromium and node_modules are there but node is not"; exit 1; }
[ -f "$web/dist/index.html" ] || { echo "FAIL: $web/dist is not built (npm run build in web/)"; exit 1; }

rm -rf "$work" && mkdir -p "$work"
source "$here/../integration/server_lib.sh"
"$bin/rmgs-sim" --preset small_loop --duration 30 --out "$work/sim" > "$work/sim.log"
echo "e2e-token" > "$work/token"
start_server "$bin" "$work" --token-file "$work/token" --web-root "$web/dist"
[ -n "$http_addr" ] || { cat "$work/server.log"; echo "FAIL: no listening http= line"; exit 1; }
url="http://$http_addr"
echo "server at grpc=$addr http=$http_addr"

# The static app needs no token; the API does.
code=$(curl -s -o "$work/index.html" -w '%{http_code}' "$url/")
[ "$code" = 200 ] && grep -q '<div id="app">' "$work/index.html" || { echo "FAIL: GET / answered $code"; exit 1; }
code=$(curl -s -o /dev/null -w '%{http_code}' "$url/api/v1/sessions")
[ "$code" = 401 ] || { echo "FAIL: the API without the token answered $code"; exit 1; }

"$bin/rmgs-upload" "$work/sim/small_loop.bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
  --sensors "$work/sim/sensors.yaml" --rate 1 --refine-iters 10 --token-file "$work/token" \
  > "$work/upload.log" 2>&1 &
upload=$!
trap 'kill -9 $pid $upload 2>/dev/null || true' EXIT

browser() {  # browser NAME URL [viewer_browser.mjs options]: runs one page, keeps its e2e line
  local name=$1 page=$2
  shift 2
  if ! node "$here/viewer_browser.mjs" --web "$web" --chromium "$chromium" --url "$page" \
      --out "$work/$name" "$@" > "$work/$name.log" 2>&1; then
    grep -v 'dbus\|pid=' "$work/$name.log"
    echo "FAIL: $name page (see $work/$name/browser.log)"
    exit 1
  fi
  grep -v 'dbus\|pid=' "$work/$name.log"
  tail -1 "$work/$name.log" | grep -q '^e2e: ' || { echo "FAIL: $name page printed no e2e line"; exit 1; }
}

# Live: `/` opens the default target, the live session, once it exists (the page waits).
# The picture is judged 30 s after the first tiles, when the 30 s stream is over: in
# software GL (~1 frame/s) Spark draws nothing while a live map rebuilds its chunks every
# publish tick; tiles, acks and the latency are checked live.
browser live "$url/?token=e2e-token" --min-tiles 1 --min-gaussians 500 --timeout-s 120 --fps-s 3 --settle-s 30
live_line=$(tail -1 "$work/live.log")

wait $upload || { tail -20 "$work/upload.log"; echo "FAIL: upload"; exit 1; }
trap 'kill -9 $pid 2>/dev/null || true' EXIT
last=$(tail -1 "$work/upload.log")
[[ "$last" =~ ^session=ses-[0-9]+\ map=(map-[0-9]+)\ frames=([0-9]+)\ rejected=0$ ]] ||
  { echo "FAIL: upload's last line: $last"; exit 1; }
map=${BASH_REMATCH[1]}

# Stored map: the whole small_loop map, its picture and the frame rate on it.
browser map "$url/?map=$map&token=e2e-token" --min-tiles 1 --min-gaussians 1000 --timeout-s 120 \
  --fps-s 5 --no-latency
map_line=$(tail -1 "$work/map.log")

# The list shows the session and its map; a wrong token and an unknown session are shown
# on the page, not silently ignored.
page_text() {  # page_text URL TEXT [SELECTOR]
  node "$here/viewer_text.mjs" --web "$web" --chromium "$chromium" --url "$1" --expect "$2" \
    ${3:+--selector "$3"} > "$work/text.log" 2>&1 || { grep -v 'dbus\|pid=' "$work/text.log"; echo "FAIL: $1"; exit 1; }
  grep -v 'dbus\|pid=' "$work/text.log"
}
page_text "$url/?list&token=e2e-token" "$map" "table"
page_text "$url/?list&token=e2e-token" "ses-" "table"
page_text "$url/?token=wrong" "unauthorized"
page_text "$url/?session=ses-none&token=e2e-token" "unknown session"

stop_server
field() { sed -n "s/.* $2=\([0-9.a-z]*\).*/\1/p" <<< "$1"; }
echo "screenshots: $work/live/viewer.png $work/map/viewer.png"
echo "e2e: tiles=$(field "$map_line" tiles) gaussians=$(field "$map_line" gaussians) fps=$(field "$map_line" fps) latency_p50_ms=$(field "$live_line" latency_p50_ms)"
