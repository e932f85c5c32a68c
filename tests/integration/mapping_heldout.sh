#!/usr/bin/env bash
# rmgs-map end to end on a short simulated walk with ground-truth poses, then `rmgs run`
# (the same command under the offline runner's name) with the front-end's poses; every
# output file is written and the held-out PSNR (the last line) clears the bound.
# usage: mapping_heldout.sh BIN_DIR WORK_DIR [MIN_PSNR_DB]
set -euo pipefail
bin=$1
work=$2
min_psnr=${3:-20}
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-sim" --preset small_loop --duration 15 --out "$work" > "$work/sim.log"
for run in gt frontend; do
  poses=()
  cmd=("$bin/rmgs" run)
  [ "$run" = gt ] && poses=(--poses "$work/groundtruth.tum") && cmd=("$bin/rmgs-map")
  "${cmd[@]}" "$work/small_loop.bag" --dataset "$work/dataset.yaml" \
    --sensors "$work/sensors.yaml" "${poses[@]}" --refine-iters 150 --out "$work/map_$run" \
    --log-level warn > "$work/map_$run.log" 2>&1 || { tail -20 "$work/map_$run.log"; exit 1; }
  for f in map.ply trajectory.tum report.json heldout.md growth.csv segments.csv; do
    [ -s "$work/map_$run/$f" ] || { echo "FAIL: $run: $f missing"; exit 1; }
  done
  ls "$work/map_$run/views/"*.png > /dev/null || { echo "FAIL: $run: no view PNG"; exit 1; }
  last=$(tail -1 "$work/map_$run.log")
  psnr=$(echo "$last" | sed -n 's/^psnr_mean=\([0-9.]*\) ssim_mean=.*/\1/p')
  [ -n "$psnr" ] || { echo "FAIL: $run: last line is not psnr_mean=..: $last"; exit 1; }
  echo "$run: $last (bound psnr >= $min_psnr)"
  awk -v p="$psnr" -v m="$min_psnr" 'BEGIN { exit !(p >= m) }' || { echo "FAIL: $run PSNR $psnr < $min_psnr"; exit 1; }
done
# Tracking first (issue 19): the front-end run reports how tracking kept up and writes the
# front-end's own poses, whose ATE is the front-end's inside the pipeline.
python3 - "$work/map_frontend/report.json" "$work/map_gt/report.json" <<'PY' || exit 1
import json, sys
fe, gt = (json.load(open(p))["tracking"] for p in sys.argv[1:3])
ms = fe["latency_ms"]
ok = (fe["frames"] > 100 and 0 < ms["p50"] <= ms["p90"] <= ms["p99"] <= ms["max"]
      and fe["resets"] == 0 and fe["shed"]["max_level"] == 0)  # --rate max: never shed
print("tracking:", fe)
if not ok:
    sys.exit("FAIL: the front-end run's tracking figures: %s" % fe)
if gt["frames"] == 0 or gt["resets"] != 0:
    sys.exit("FAIL: given poses: %s" % gt)
PY
ate=$("$bin/rmgs-eval" ate --gt "$work/groundtruth.tum" --est "$work/map_frontend/trajectory_frontend.tum" |
  sed -n 's/^ate_rmse_m=//p')
echo "front-end inside the pipeline: ATE $ate m (bound 6 mm, as integration.odometry_ate)"
awk -v a="$ate" 'BEGIN { exit !(a > 0 && a < 0.006) }' || { echo "FAIL: ATE $ate"; exit 1; }
