#!/usr/bin/env bash
# The main job end to end on the embedded defaults: installs, builds, generates the
# small_loop simulated dataset (bag, ground truth, calibration, manifest), runs the
# LiDAR-inertial-visual front-end on it and scores its trajectory against the ground
# truth, then builds the Gaussian map from the front-end's poses (paced at the recorded
# rate, two minutes of refinement) and scores it on the held-out views. Output goes to
# data/demo/ (or $RMGS_DEMO_DIR); the map and its report to data/demo/map/.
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
echo "demo: dataset, estimate, ATE plot and the map (map/: map.ply, report.json, views/) in $OUT:"
ls -l "$OUT"
