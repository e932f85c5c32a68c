#!/usr/bin/env bash
# Mapping back-end figures (issue 5) as markdown tables:
#   1. small_loop held-out PSNR / SSIM with ground-truth poses and with front-end poses,
#      with the real-time factor and the total wall time over the stream duration;
#   2. the ablation in the paper's Table III format on small_loop (ground-truth poses):
#      points only / no PCA / no FFM / full (full and no PCA with the test ONNX model of
#      tests/mapping/make_test_ffm.py: it shows the model branch running, it is not trained),
#      each with the same number of optimizer iterations (unpaced stream, then a fixed
#      refinement count), so the comparison does not depend on the machine's load;
#   3. the real RGB-D frames of ../shared/data/real/rgbd_3dmatch: train on frames 0 and 2,
#      PSNR / SSIM on frame 1 (depth back-projected as the point source, poses given);
#   4. map growth on campus_loop (front-end poses): Gaussians and memory over time, and what
#      the revisits add.
# usage: bench/bench_mapping.sh [--data DIR] [--bin DIR] [--out DIR] [--refine-s N]
#                               [--ablation-iters N] [--only 1,2,3,4]
# Datasets are generated into DATA/<preset> when missing (rmgs-sim). Every run's outputs
# (report.json, heldout.md, views/*.png, growth.csv) stay under OUT (default build/bench_mapping).
set -euo pipefail
data=data
bin=build/bin
out=build/bench_mapping
refine=240
ablation_iters=800
only=1,2,3,4
while [ $# -gt 0 ]; do
  case $1 in
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --refine-s) refine=$2; shift 2 ;;
    --ablation-iters) ablation_iters=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    -h|--help) sed -n 2,17p "$0"; exit 0 ;;
    *) echo "bench_mapping.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs-map rmgs-bag; do
  [ -x "$bin/$t" ] || { echo "bench_mapping.sh: $bin/$t not built" >&2; exit 1; }
done
mkdir -p "$out"
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "Mapping benchmark on $cpu, $(nproc) threads; refinement ${refine} s per run"
echo

gen() {  # gen PRESET DIR: the simulated dataset, with its held-out views declared
  local preset=$1 dir=$2
  local f
  for f in "$preset.bag" dataset.yaml sensors.yaml groundtruth.tum held_out.txt; do
    if [ ! -s "$dir/$f" ]; then
      echo "generating $dir ($preset; $f was missing)" >&2
      rm -rf "$dir"
      "$bin/rmgs-sim" --preset "$preset" --out "$dir" > /dev/null
      break
    fi
  done
  # Datasets generated before the evaluation section existed: declare it.
  grep -q '^evaluation:' "$dir/dataset.yaml" ||
    printf 'evaluation:\n  held_out_stamps: held_out.txt\n' >> "$dir/dataset.yaml"
}

# field JSON KEY...: a number from report.json (python3, no jq on a bare machine).
field() {
  python3 -c "import json,sys; j=json.load(open(sys.argv[1]))
for k in sys.argv[2:]: j=j[k]
print(j)" "$@"
}

# map NAME BAG DIR ARGS...: one rmgs-map run into OUT/NAME; prints nothing, fails loudly.
map() {
  local name=$1 bag=$2 dir=$3; shift 3
  "$bin/rmgs-map" "$bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
    --out "$out/$name" --log-level warn "$@" > "$out/$name.log" 2>&1 ||
    { echo "bench_mapping.sh: rmgs-map $name failed, see $out/$name.log" >&2; tail -5 "$out/$name.log" >&2; exit 1; }
}

row() {  # row LABEL NAME: | label | PSNR | SSIM | PSNR aligned | Gaussians | rt factor | total/stream | RSS |
  local r="$out/$2/report.json"
  printf '| %s | %.2f | %.4f | %.2f | %s | %.2f | %.2f | %.0f |\n' "$1" \
    "$(field "$r" heldout psnr_mean)" "$(field "$r" heldout ssim_mean)" \
    "$(field "$r" heldout psnr_aligned_mean)" "$(field "$r" optimizer gaussians)" \
    "$(field "$r" timing x_real_time)" "$(field "$r" timing total_over_stream)" \
    "$(field "$r" timing peak_rss_mib)"
}

header() {
  echo "| $1 | PSNR dB | SSIM | PSNR exposure-aligned | Gaussians | live x real time | total / stream | peak RSS MiB |"
  echo "|---|---|---|---|---|---|---|---|"
}

sl="$data/small_loop"
case ",$only," in *,1,*|*,2,*) gen small_loop "$sl" ;; esac

if [[ ",$only," == *,1,* ]]; then
  echo "### small_loop (30 s), paced at the recorded rate, then ${refine} s refinement"
  header "poses"
  map sl_gt "$sl/small_loop.bag" "$sl" --poses "$sl/groundtruth.tum" --rate 1 --refine-s "$refine" --init no_ffm
  row "ground truth" sl_gt
  map sl_fe "$sl/small_loop.bag" "$sl" --rate 1 --refine-s "$refine" --init no_ffm
  row "front-end (livo)" sl_fe
  map sl_fe_max "$sl/small_loop.bag" "$sl" --rate max --refine-s "$refine" --init no_ffm
  row "front-end (livo), unpaced" sl_fe_max
  echo
fi

if [[ ",$only," == *,2,* ]]; then
  model="$out/test_ffm.onnx"
  /usr/bin/python3 tests/mapping/make_test_ffm.py "$model" 256 320
  cat > "$out/test_ffm.yaml" <<EOF
mapping:
  ffm:
    model: $PWD/$model
    outputs:
      scale_ratio: {tensor: scale}
      quaternion: {tensor: quat}
      opacity: {tensor: opacity}
      sh_dc: {tensor: sh}
      validity: {tensor: valid, threshold: 0.5}
EOF
  echo "### Ablation (paper Table III format), small_loop, ground-truth poses, unpaced, ${ablation_iters} refinement iterations"
  header "variant"
  for v in points no_pca no_ffm full; do
    map "abl_$v" "$sl/small_loop.bag" "$sl" --poses "$sl/groundtruth.tum" --rate max \
      --refine-iters "$ablation_iters" --init "$v" --config "$out/test_ffm.yaml"
    row "$v" "abl_$v"
  done
  echo
fi

if [[ ",$only," == *,3,* ]]; then
  rgbd=../shared/data/real/rgbd_3dmatch
  if [ -d "$rgbd" ]; then
    "$bin/rmgs-bag" from-rgbd "$rgbd" --out-dir "$out/rgbd" --held-out 1 > /dev/null
    echo "### Real RGB-D (3DMatch, 3 frames): trained on frames 0 and 2, scored on frame 1"
    header "data"
    map rgbd_map "$out/rgbd/rgbd.bag" "$out/rgbd" --poses "$out/rgbd/groundtruth.tum" \
      --refine-iters 200 --init no_ffm --config config/mapping_rgbd.yaml
    row "rgbd_3dmatch" rgbd_map
    echo
  else
    echo "(skipping the RGB-D run: $rgbd not found)"
  fi
fi

if [[ ",$only," == *,4,* ]]; then
  cl="$data/campus_loop"
  gen campus_loop "$cl"
  map campus "$cl/campus_loop.bag" "$cl" --rate 1 --init no_ffm --refine-s 30
  r="$out/campus/report.json"
  echo "### Map growth, campus_loop, front-end poses (growth.csv has every second)"
  echo "| stream s | Gaussians | segments | RSS MiB |"
  echo "|---|---|---|---|"
  python3 - "$r" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
g = j["growth"]
total = g[-1]["stream_s"]
for q in (0.25, 0.5, 0.75, 1.0):
    s = min(g, key=lambda x: abs(x["stream_s"] - q * total))
    print(f"| {s['stream_s']:.0f} | {s['gaussians']} | {s['segments']} | {s['rss_mib']:.0f} |")
rv = j["revisits"]
print()
print(f"revisits: {rv['segments']} segments back in mapped places added {rv['inserted']} of "
      f"{rv['candidates']} candidate Gaussians = {100 * rv['added_ratio']:.1f}% of the "
      f"{rv['map_before']} mapped before them")
EOF
  echo
fi
