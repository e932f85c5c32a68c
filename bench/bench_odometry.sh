#!/usr/bin/env bash
# Front-end accuracy, speed and memory on the simulator presets, both modes, as a markdown
# table; then the robustness runs (IMU in m/s², 20% LiDAR dropout, a 2 s camera blackout).
# usage: bench/bench_odometry.sh [--presets a,b,c] (default: all four presets) [--data DIR] [--bin DIR] [--no-robustness]
#        [--config F.yaml] (a `frontend:` section for every run, e.g. config/bench/fast_livo2_imu_noise.yaml)
# Datasets are generated into DATA/<preset> when missing (rmgs-sim; minutes for long_drive).
set -euo pipefail
presets=small_loop,campus_loop,long_drive,corridor
data=data
bin=build/bin
robustness=1
config=()
while [ $# -gt 0 ]; do
  case $1 in
    --presets) presets=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --no-robustness) robustness=0; shift ;;
    --config) config=(--config "$2"); shift 2 ;;
    -h|--help) sed -n 2,6p "$0"; exit 0 ;;
    *) echo "bench_odometry.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs-odometry rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_odometry.sh: $bin/$t not built" >&2; exit 1; }
done
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "Front-end benchmark on $cpu, $(nproc) threads"
echo

# run DIR BAGNAME MODE LABEL: one odometry run and its table row.
run() {
  local dir=$1 name=$2 mode=$3 label=$4 log row ate
  log=$(mktemp)
  "$bin/rmgs-odometry" "$dir/$name.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
    --mode "$mode" --out "$dir/est_$mode.tum" --log-level warn "${config[@]}" > "$log" 2>/dev/null
  ate=$("$bin/rmgs-eval" ate --gt "$dir/groundtruth.tum" --est "$dir/est_$mode.tum" | tail -1 | sed 's/^ate_rmse_m=//')
  # rmgs-odometry's row: | frames | mean | median | p99 | max | RSS | voxels | x real time |
  row=$(grep -E '^\| [0-9]+ \|' "$log" | head -1)
  local rec
  rec=$(grep -o 'recoveries [0-9]*' "$log" | awk '{print $2}')
  echo "$row" | awk -F'|' -v l="$label" -v m="$mode" -v a="$ate" -v r="$rec" \
    '{ printf "| %s | %s | %s | %.4f | %s | %s | %s | %s | %s |\n", l, m, $2+0, a, $4+0, $5+0, $7+0, $9+0, r }'
  rm -f "$log"
}

gen() {  # gen PRESET DIR [rmgs-sim options...]
  local preset=$1 dir=$2; shift 2
  if [ ! -s "$dir/$preset.bag" ]; then
    echo "generating $dir ($preset $*)" >&2
    "$bin/rmgs-sim" --preset "$preset" --out "$dir" "$@" > /dev/null
  fi
}

echo "| dataset | mode | frames | ATE RMSE m | median ms | p99 ms | peak RSS MiB | x real time | recoveries |"
echo "|---|---|---|---|---|---|---|---|---|"
IFS=, read -ra list <<< "$presets"
for p in "${list[@]}"; do
  gen "$p" "$data/$p"
  run "$data/$p" "$p" livo "$p"
  run "$data/$p" "$p" lio "$p"
done
if [ "$robustness" = 1 ]; then
  gen small_loop "$data/small_loop_mps2" --accel-unit mps2
  run "$data/small_loop_mps2" small_loop livo "small_loop, IMU in m/s²"
  gen small_loop "$data/small_loop_dropout" --lidar-dropout 0.2
  run "$data/small_loop_dropout" small_loop livo "small_loop, 20% LiDAR scans dropped"
  gen small_loop "$data/small_loop_blackout" --camera-blackout 12:2
  run "$data/small_loop_blackout" small_loop livo "small_loop, camera off 12–14 s"
fi
