#!/usr/bin/env bash
# The main job end to end on the embedded defaults: installs, builds, generates the
# small_loop simulated dataset (bag, ground truth, calibration, manifest), runs the
# LiDAR-inertial-visual front-end on it and scores its trajectory against the ground
# truth. Output goes to data/demo/ (or $RMGS_DEMO_DIR).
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
echo "demo: dataset, estimate and ATE plot in $OUT:"
ls -l "$OUT"
