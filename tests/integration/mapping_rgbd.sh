#!/usr/bin/env bash
# rmgs-map on REAL data: the three 3DMatch RGB-D frames (../shared/data/real/rgbd_3dmatch)
# converted to a bag by rmgs-bag from-rgbd, trained on frames 0 and 2 with the given poses,
# scored on frame 1. Skips (77) when the shared data is absent.
# usage: mapping_rgbd.sh BIN_DIR WORK_DIR SOURCE_DIR [MIN_PSNR_DB]
set -euo pipefail
bin=$1
work=$2
src=$3
min_psnr=${4:-18}
data="$src/../shared/data/real/rgbd_3dmatch"
[ -d "$data" ] || { echo "SKIP: $data not found"; exit 77; }
rm -rf "$work" && mkdir -p "$work"
"$bin/rmgs-bag" from-rgbd "$data" --out-dir "$work/bag" --held-out 1 > "$work/convert.log"
"$bin/rmgs-map" "$work/bag/rgbd.bag" --dataset "$work/bag/dataset.yaml" \
  --sensors "$work/bag/sensors.yaml" --poses "$work/bag/groundtruth.tum" \
  --config "$src/config/mapping_rgbd.yaml" --refine-iters 60 --out "$work/map" \
  --log-level warn > "$work/map.log" 2>&1 || { tail -20 "$work/map.log"; exit 1; }
last=$(tail -1 "$work/map.log")
psnr=$(echo "$last" | sed -n 's/^psnr_mean=\([0-9.]*\) ssim_mean=.*/\1/p')
[ -n "$psnr" ] || { echo "FAIL: last line is not psnr_mean=..: $last"; exit 1; }
grep -q '| kf_1 |' "$work/map/heldout.md" || { echo "FAIL: frame 1 is not the held-out view"; exit 1; }
echo "rgbd_3dmatch frame 1: $last (bound psnr >= $min_psnr)"
awk -v p="$psnr" -v m="$min_psnr" 'BEGIN { exit !(p >= m) }' || { echo "FAIL: PSNR $psnr < $min_psnr"; exit 1; }
