#!/usr/bin/env bash
# The main job end to end on the embedded defaults: installs, builds, generates the
# small_loop simulated dataset (bag, ground truth, calibration, manifest), runs the
# LiDAR-inertial-visual front-end on it and scores its trajectory against the ground
# truth, then builds the Gaussian map from the front-end's poses (paced at the recorded
# rate, two minutes of refinement) and scores it on the held-out views; finally the same
# through the service: rmgs-server on a free loopback port with its embedded SQLite store,
# rmgs-upload streaming the bag, the report, rmgs-maps listing the stored map, SIGTERM.
# Output goes to data/demo/ (or $RMGS_DEMO_DIR); the offline map and its report to
# data/demo/map/, the server's store to data/demo/server/.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/setup.sh
deploy/build.sh
BUILD_DIR=${RMGS_BUILD_DIR:-build}
OUT=${RMGS_DEMO_DIR:-data/demo}
mkdir -p "$OUT"
"$BUILD_DIR/bin/rmgs-sim" --preset small_loop --out "$OUT"
echo
"$BUILD_DIR/bin/rmgs-bag" info "$OUT/small_loop.bag" --dataset "$OUT/dataset.yaml"
echo
"$BUILD_DIR/bin/rmgs-odometry" "$OUT/small_loop.bag" --dataset "$OUT/dataset.yaml" \
  --sensors "$OUT/sensors.yaml" --out "$OUT/estimate.tum"
echo
"$BUILD_DIR/bin/rmgs-eval" ate --gt "$OUT/groundtruth.tum" --est "$OUT/estimate.tum" \
  --plot "$OUT/ate.png"
echo
"$BUILD_DIR/bin/rmgs-map" "$OUT/small_loop.bag" --dataset "$OUT/dataset.yaml" \
  --sensors "$OUT/sensors.yaml" --rate 1 --refine-s 120 --out "$OUT/map"
echo
rm -rf "$OUT/server"
"$BUILD_DIR/bin/rmgs-server" --grpc-port 0 --data-dir "$OUT/server" > "$OUT/server.log" 2>&1 &
server_pid=$!
trap 'kill $server_pid 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  grep -q '^listening grpc=' "$OUT/server.log" && break
  sleep 0.1
done
addr=$(sed -n 's/^listening grpc=//p' "$OUT/server.log")
echo "rmgs-server listening at $addr (log $OUT/server.log)"
"$BUILD_DIR/bin/rmgs-upload" "$OUT/small_loop.bag" --server "$addr" --dataset "$OUT/dataset.yaml" \
  --sensors "$OUT/sensors.yaml" --rate max --refine-iters 300
"$BUILD_DIR/bin/rmgs-maps" --server "$addr" list
kill -TERM $server_pid
wait $server_pid
trap - EXIT
echo
echo "demo: dataset, estimate, ATE plot and the map (map/: map.ply, report.json, views/) in $OUT:"
ls -l "$OUT"
