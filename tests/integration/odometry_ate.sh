#!/usr/bin/env bash
# The front-end on a short simulated walk, in both modes, scored by rmgs-eval against the
# simulator's ground truth: the ATE (SE3-aligned) must stay under the bound.
# usage: odometry_ate.sh BIN_DIR WORK_DIR [MAX_ATE_M]
set -euo pipefail
bin=$1
work=$2
max_ate=${3:-0.05}
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 15 --out "$work" > "$work/sim.log"
for mode in lio livo; do
  "$bin/rmgs-odometry" "$work/small_loop.bag" --dataset "$work/dataset.yaml" \
    --sensors "$work/sensors.yaml" --mode "$mode" --out "$work/est_$mode.tum" --log-level warn \
    > "$work/odometry_$mode.log"
  ate=$("$bin/rmgs-eval" ate --gt "$work/groundtruth.tum" --est "$work/est_$mode.tum" \
    --plot "$work/ate_$mode.png" | tail -1 | sed 's/^ate_rmse_m=//')
  echo "$mode: ATE RMSE $ate m (bound $max_ate m)"
  awk -v a="$ate" -v m="$max_ate" 'BEGIN { exit !(a < m) }' || { echo "FAIL: $mode ATE $ate >= $max_ate"; exit 1; }
done
