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
