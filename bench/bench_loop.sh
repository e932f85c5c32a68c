#!/usr/bin/env bash
# Loop-closure figures (issue 7) as a markdown table: each preset through `rmgs run`
# (front-end poses, unpaced, N refinement iterations) with loop closure and without, with
# the front-end config given (default config/bench/degraded_frontend.yaml: the simulator's
# odometry with the defaults barely drifts): ATE of the corrected trajectory (rmgs-eval
# against groundtruth.tum), held-out PSNR, loops applied / consistent / rejected, median
# seconds per applied loop, the closer's busy time and its share of the run. --loop-keys F:
# a file of `key: value` lines added to the loop: section of the runs with loop closure
# (e.g. the previous defaults, to compare against the current ones).
# --trials: instead, each preset runs once recording every registration the closer tries
# (rmgs run --loop-trials) with candidates out to --radius m, every loopframe searching and
# nothing applied (the odometry's drift stays in every trial), then
# rmgs-bench-loop-register registers them all again under other settings (its tables).
# usage: bench/bench_loop.sh [--presets campus_loop,long_drive] [--data DIR] [--bin DIR]
#                            [--out DIR] [--refine-iters N] [--frontend F.yaml]
#                            [--loop-keys F] [--trials [--radius M] [--max-trials N]]
set -euo pipefail
presets=campus_loop
data=data
bin=build/bin
out=build/bench_loop
refine=10
frontend=config/bench/degraded_frontend.yaml
loop_keys=
trials=0
radius=20
max_trials=0
while [ $# -gt 0 ]; do
  case $1 in
    --loop-keys) loop_keys=$2; shift 2 ;;
    --trials) trials=1; shift ;;
    --radius) radius=$2; shift 2 ;;
    --max-trials) max_trials=$2; shift 2 ;;
    --presets) presets=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --refine-iters) refine=$2; shift 2 ;;
    --frontend) frontend=$2; shift 2 ;;
    -h|--help) sed -n 2,15p "$0"; exit 0 ;;
    *) echo "bench_loop.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_loop.sh: $bin/$t not built" >&2; exit 1; }
done
mkdir -p "$out"
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
IFS=, read -r -a list <<< "$presets"

. "$(dirname "$0")/preset_data.sh"
prepare() { prepare_preset "$data" "$bin" "$1"; }  # the dataset, with its held-out views

run() {  # run PRESET NAME CONFIG [args]: rmgs run into $out/NAME
  local p=$1 name=$2 cfg=$3 dir=$data/$1
  shift 3
  "$bin/rmgs" run "$dir/$p.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
    --out "$out/$name" --refine-iters "$refine" --config "$cfg" "$@" > "$out/$name.log" 2>&1 ||
    { tail -5 "$out/$name.log" >&2; echo "bench_loop.sh: $name failed" >&2; exit 1; }
}

if [ "$trials" = 1 ]; then
  [ -x "$bin/rmgs-bench-loop-register" ] || { echo "bench_loop.sh: $bin/rmgs-bench-loop-register not built" >&2; exit 1; }
  args=()
  for p in "${list[@]}"; do
    prepare "$p"
    cfg=$out/$p-trials.yaml
    cp "$frontend" "$cfg"
    # Every loopframe searches out to the radius; a registration that passes counts as
    # consistent, so none is applied and each trial sees the odometry as it drifted.
    printf 'loop:\n  in_session_loops: true\n  candidate_radius_m: %s\n  loopframes_between_loops: 0\n  min_loop_correction_m: 100\n  min_loop_correction_deg: 90\n' \
      "$radius" >> "$cfg"
    rm -rf "$out/$p-trials"
    start=$(date +%s)
    run "$p" "$p-run" "$cfg" --loop-trials "$out/$p-trials"
    echo "$p: $(ls "$out/$p-trials" | grep -c '\.txt$') trials recorded in $(( $(date +%s) - start )) s" >&2
    args+=(--trials "$out/$p-trials" --gt "$data/$p/groundtruth.tum")
  done
  extra=()
  [ "$max_trials" -gt 0 ] && extra=(--max-trials "$max_trials")
  echo "Front-end config $frontend; candidates within $radius m"
  "$bin/rmgs-bench-loop-register" "${args[@]}" "${extra[@]}"
  exit 0
fi

echo "Loop closure on $cpu, $(nproc) threads; front-end config $frontend; $refine refinement iterations${loop_keys:+; loop keys from $loop_keys}"
echo
echo "| preset | loop closure | ATE RMSE m | PSNR dB | loops applied | consistent | rejected | s per loop (median) | closer busy s | share of run | run s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for p in "${list[@]}"; do
  prepare "$p"
  dir=$data/$p
  for v in on off; do
    cfg=$out/$p-$v.yaml
    cp "$frontend" "$cfg"
    if [ "$v" = off ]; then
      printf 'loop:\n  enabled: false\n' >> "$cfg"
    else  # explicit, whatever the default (loop_closure_config.hpp)
      printf 'loop:\n  in_session_loops: true\n' >> "$cfg"
      [ -z "$loop_keys" ] || sed 's/^ */  /' "$loop_keys" >> "$cfg"
    fi
    run "$p" "$p-$v" "$cfg"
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
