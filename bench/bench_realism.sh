#!/usr/bin/env bash
# Front-end accuracy on the realism profiles (issue 19), both modes, as a markdown table:
# each preset with the profiles ideal, typical and harsh, then the first preset with each
# typical effect alone (rmgs-sim --realism typical --realism-only EFFECT).
# usage: bench/bench_realism.sh [--presets a,b,c] (default: campus_loop) [--profiles ideal,typical,harsh]
#        [--effects e1,e2 | --no-effects] (default: every effect of rmgs-sim --list-realism)
#        [--duration S] (shorter datasets, e.g. 15 to check the script) [--data DIR] [--bin DIR]
#        [--config F.yaml] (a `frontend:` section for every run) [--fresh] (regenerate datasets)
# Datasets are generated into DATA/realism/<preset>_<variant>[_<S>s] when missing.
set -euo pipefail
presets=campus_loop
profiles=ideal,typical,harsh
effects=all
duration=
data=data
bin=build/bin
config=()
fresh=0
while [ $# -gt 0 ]; do
  case $1 in
    --presets) presets=$2; shift 2 ;;
    --profiles) profiles=$2; shift 2 ;;
    --effects) effects=$2; shift 2 ;;
    --no-effects) effects=; shift ;;
    --duration) duration=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --config) config=(--config "$2"); shift 2 ;;
    --fresh) fresh=1; shift ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "bench_realism.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs-odometry rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_realism.sh: $bin/$t not built" >&2; exit 1; }
done
if [ "$effects" = all ]; then
  # The effect column of --list-realism, in documentation order, each once.
  effects=$("$bin/rmgs-sim" --list-realism | awk 'NR > 1 && !seen[$5]++ { print $5 }' | paste -sd,)
fi
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
echo "Realism benchmark on $cpu, $(nproc) threads, commit $commit${duration:+, ${duration} s datasets}"
echo

# gen PRESET DIR [rmgs-sim options...]: the dataset, unless it is there (and not --fresh).
gen() {
  local preset=$1 dir=$2; shift 2
  if [ "$fresh" = 1 ] || [ ! -s "$dir/$preset.bag" ]; then
    echo "generating $dir ($preset $*)" >&2
    rm -rf "$dir"
    local err
    err=$(mktemp)  # the progress bar, and the reason when it fails
    if ! "$bin/rmgs-sim" --preset "$preset" --out "$dir" ${duration:+--duration "$duration"} "$@" \
        > /dev/null 2> "$err"; then
      cat "$err" >&2
      rm -f "$err"
      exit 1
    fi
    rm -f "$err"
  fi
}

# run DIR PRESET MODE VARIANT: one odometry run and its table row.
run() {
  local dir=$1 preset=$2 mode=$3 variant=$4 log eval row ate rpe path rec calib=-
  log=$(mktemp)
  eval=$(mktemp)
  if ! "$bin/rmgs-odometry" "$dir/$preset.bag" --dataset "$dir/dataset.yaml" \
      --sensors "$dir/sensors.yaml" --mode "$mode" --out "$dir/est_$mode.tum" --log-level warn \
      --calibration-out "$dir/calib_$mode.csv" "${config[@]}" > "$log" 2>/dev/null; then
    echo "| $preset | $variant | $mode | failed | | | | | | |"
    rm -f "$log" "$eval"
    return
  fi
  "$bin/rmgs-eval" ate --gt "$dir/groundtruth.tum" --est "$dir/est_$mode.tum" --rpe-m 10 \
    > "$eval" 2>/dev/null || true
  ate=$(sed -n 's/^ate_rmse_m=//p' "$eval")
  rpe=$(awk '/^rpe 10m \[%\]/ { print $4 }' "$eval")  # rmse, % of 10 m
  path=$(jq .path_length_m "$dir/manifest.json")
  # rmgs-odometry's row: | frames | mean | median | p99 | max | RSS | voxels | x real time |
  row=$(grep -E '^\| [0-9]+ \|' "$log" | head -1)
  rec=$(grep -o 'recoveries [0-9]*' "$log" | awk '{ print $2 }')
  # The online camera calibration's final error against the truth: rotation deg / time ms.
  if [ "$mode" = livo ] && [ "$(wc -l < "$dir/calib_$mode.csv")" -gt 1 ]; then
    calib=$(python3 "$(dirname "$0")/calibration_error.py" "$dir/manifest.json" \
      "$dir/calib_$mode.csv" | awk '{ printf "%s° / %s ms", $1, $2 }') || calib=failed
  fi
  echo "$row" | awk -F'|' -v p="$preset" -v v="$variant" -v m="$mode" -v a="${ate:-nan}" \
    -v r="${rpe:--}" -v len="$path" -v n="${rec:-0}" -v c="$calib" \
    '{ pct = (a == "nan" || len == 0) ? "-" : sprintf("%.4f", 100 * a / len)
       printf "| %s | %s | %s | %.4f | %s | %s | %s | %s | %s | %s |\n", p, v, m, a, pct, r, $4 + 0, $5 + 0, n, c }'
  rm -f "$log" "$eval"
}

# bench PRESET VARIANT [rmgs-sim options...]: generate, then livo and lio.
bench() {
  local preset=$1 variant=$2 dir; shift 2
  local slug=${variant// /_}
  dir="$data/realism/${preset}_${slug}${duration:+_${duration}s}"
  gen "$preset" "$dir" "$@"
  run "$dir" "$preset" livo "$variant"
  run "$dir" "$preset" lio "$variant"
}

echo "| dataset | realism | mode | ATE RMSE m | ATE % of path | RPE 10 m % | median ms | p99 ms | recoveries | camera calibration error (rotation / time offset) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
IFS=, read -ra preset_list <<< "$presets"
IFS=, read -ra profile_list <<< "$profiles"
for p in "${preset_list[@]}"; do
  for r in "${profile_list[@]}"; do
    bench "$p" "$r" --realism "$r"
  done
done
if [ -n "$effects" ]; then
  IFS=, read -ra effect_list <<< "$effects"
  for e in "${effect_list[@]}"; do
    bench "${preset_list[0]}" "typical only $e" --realism typical --realism-only "$e"
  done
fi
