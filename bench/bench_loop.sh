#!/usr/bin/env bash
# Loop-closure figures (issue 7) as a markdown table: each preset through `rmgs run`
# (front-end poses, unpaced, N refinement iterations) with loop closure and without, with
# the front-end config given (default config/bench/degraded_frontend.yaml: the simulator's
# odometry with the defaults barely drifts): ATE of the corrected trajectory (rmgs-eval
# against groundtruth.tum), held-out PSNR, loops applied / consistent / rejected, median
# seconds per applied loop, the closer's busy time and its share of the run.
# usage: bench/bench_loop.sh [--presets campus_loop,long_drive] [--data DIR] [--bin DIR]
#                            [--out DIR] [--refine-iters N] [--frontend F.yaml]
set -euo pipefail
presets=campus_loop
data=data
bin=build/bin
out=build/bench_loop
refine=10
frontend=config/bench/degraded_frontend.yaml
while [ $# -gt 0 ]; do
  case $1 in
    --presets) presets=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --refine-iters) refine=$2; shift 2 ;;
    --frontend) frontend=$2; shift 2 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) echo "bench_loop.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_loop.sh: $bin/$t not built" >&2; exit 1; }
done
mkdir -p "$out"
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "Loop closure on $cpu, $(nproc) threads; front-end config $frontend; $refine refinement iterations"
echo
echo "| preset | loop closure | ATE RMSE m | PSNR dB | loops applied | consistent | rejected | s per loop (median) | closer busy s | share of run | run s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
IFS=, read -r -a list <<< "$presets"
for p in "${list[@]}"; do
  dir=$data/$p
  [ -s "$dir/$p.bag" ] || { echo "generating $dir" >&2; "$bin/rmgs-sim" --preset "$p" --out "$dir" > /dev/null; }
  grep -q '^evaluation:' "$dir/dataset.yaml" ||
    printf 'evaluation:\n  held_out_stamps: held_out.txt\n' >> "$dir/dataset.yaml"
  for v in on off; do
    cfg=$out/$p-$v.yaml
    cp "$frontend" "$cfg"
    if [ "$v" = off ]; then
      printf 'loop:\n  enabled: false\n' >> "$cfg"
    else  # explicit, whatever the default (loop_closure_config.hpp)
      printf 'loop:\n  in_session_loops: true\n' >> "$cfg"
    fi
    "$bin/rmgs" run "$dir/$p.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
      --out "$out/$p-$v" --refine-iters "$refine" --config "$cfg" > "$out/$p-$v.log" 2>&1 ||
      { tail -5 "$out/$p-$v.log" >&2; echo "bench_loop.sh: $p ($v) failed" >&2; exit 1; }
    ate=$("$bin/rmgs-eval" ate --gt "$dir/groundtruth.tum" --est "$out/$p-$v/trajectory.tum" |
          sed -n 's/^ate_rmse_m=//p')
    python3 - "$out/$p-$v/report.json" "$p" "$v" "$ate" <<'PY'
import json, statistics, sys
r = json.load(open(sys.argv[1]))
l = r["loop_closure"]
secs = [x["seconds"] for x in l["loops"]]
rej = sum(l["rejections"].values())
med = f"{statistics.median(secs):.2f}" if secs else "-"
print(f"| {sys.argv[2]} | {sys.argv[3]} | {float(sys.argv[4]):.4f} | {r['psnr_mean']:.2f} | {l['accepted']} | "
      f"{l.get('consistent_with_odometry', 0)} | {rej} | {med} | {l['busy_s']:.1f} | "
      f"{100 * l['share_of_runtime']:.0f} % | {r['timing']['total_wall_s']:.0f} |")
PY
  done
done
