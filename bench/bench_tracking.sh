#!/usr/bin/env bash
# Tracking first (issue 19): the front-end's per-frame latency and ATE alone (rmgs-odometry)
# against inside the full pipeline (`rmgs run`: mapping, optimizer, loop closure within the
# session), all at the recorded rate on the same bag, as a markdown table. The pipeline runs
# twice: with the shipped `tracking:` defaults (mapping threads niced, mapping shed under
# load) and with them off (mapping_nice 0, shed false: every thread at one priority, as
# before issue 19), so the table shows what tracking-first buys.
# usage: bench/bench_tracking.sh [--presets a,b] (default small_loop,campus_loop) [--data DIR]
#        [--bin DIR] [--out DIR] [--rate R] (default 1) [--runs alone,off,on]
# Datasets are generated into DATA/<preset> when missing (rmgs-sim; minutes for long_drive).
# Latency: from a packet's push into the front-end (rmgs-odometry) or the pipeline (rmgs run)
# to the poses it completed; late = latency above the frame's period (stamp gap).
set -euo pipefail
presets=small_loop,campus_loop
data=data
bin=build/bin
out=out/bench_tracking
rate=1
runs=alone,off,on
while [ $# -gt 0 ]; do
  case $1 in
    --presets) presets=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) echo "bench_tracking.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs rmgs-odometry rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_tracking.sh: $bin/$t not built" >&2; exit 1; }
done
mkdir -p "$out"

. "$(dirname "$0")/preset_data.sh"

ate() { ate_m "$bin" "$1" "$2"; }  # ate GT EST: metres (preset_data.sh)

# rmgs-odometry's "tracking:" line -> the table's fields (the pipeline's come from report.json).
tracking_fields() {
  sed -n 's/^tracking: \([0-9]*\) poses, latency p50 \([0-9.]*\) \/ p90 \([0-9.]*\) \/ p99 \([0-9.]*\) \/ max \([0-9.]*\) ms, late \([0-9]*\), dropped \([0-9]*\), resets \([0-9]*\).*/\1 \2 \3 \4 \5 \6 \7 \8/p' "$1" | tail -1
}

rows=$out/rows.txt
: > "$rows"
IFS=, read -r -a list <<< "$presets"
IFS=, read -r -a kinds <<< "$runs"
for p in "${list[@]}"; do
  prepare_preset "$data" "$bin" "$p"
  dir=$data/$p
  for k in "${kinds[@]}"; do
    log=$out/$p-$k.log
    echo "running $p ($k) at rate $rate" >&2
    if [ "$k" = alone ]; then
      "$bin/rmgs-odometry" "$dir/$p.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
        --out "$out/$p-alone.tum" --rate "$rate" --log-level warn > "$log" 2>&1
      est=$out/$p-alone.tum
      figures="$(tracking_fields "$log") $(ate "$dir/groundtruth.tum" "$est") - - - - - -"
    else
      cfg=$out/$p-$k.yaml
      printf 'loop:\n  in_session_loops: true\n' > "$cfg"
      [ "$k" = on ] || printf 'tracking:\n  mapping_nice: 0\n  shed: false\n' >> "$cfg"
      "$bin/rmgs" run "$dir/$p.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
        --out "$out/$p-$k" --rate "$rate" --config "$cfg" --log-level warn > "$log" 2>&1 ||
        { tail -5 "$log" >&2; echo "bench_tracking.sh: $p ($k) failed" >&2; exit 1; }
      est=$out/$p-$k/trajectory_frontend.tum
      # Everything from report.json, the tracking figures included (the log's line is the
      # same figures, rounded).
      figures=$(python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
t = r["tracking"]
s = t["shed"]
lat = t["latency_ms"]
print(t["frames"], " ".join("%.1f" % lat[q] for q in ("p50", "p90", "p99", "max")),
      t["late"], t["dropped"], t["resets"], sys.argv[2],
      "%.0f" % t["waited_on_mapper_ms"], s["max_level"], s["optimizer_iterations"], s["keyframes"],
      r["optimizer"]["live_iterations"], "%.2f" % (r.get("psnr_mean") or 0))' "$out/$p-$k/report.json" \
        "$(ate "$dir/groundtruth.tum" "$est")")
    fi
    echo "$p $k $figures" >> "$rows"
  done
done

cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
echo "Tracking first on $cpu, $(nproc) threads; commit $commit; rate $rate; load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
python3 - "$rows" <<'PY'
import sys
names = {"alone": "front-end alone (rmgs-odometry)",
         "off": "full pipeline, tracking-first off",
         "on": "full pipeline, tracking-first on (defaults)"}
alone = {}
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
for r in rows:
    if r[1] == "alone":
        alone[r[0]] = float(r[10])
print("| sequence | run | poses | p50 ms | p90 ms | p99 ms | max ms | late | dropped | resets "
      "| ATE m | ATE vs alone | waited on mapper ms | shed max level | iterations shed "
      "| keyframes shed | live iterations | PSNR dB |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    p, k, poses, p50, p90, p99, mx, late, dropped, resets, ate = r[:11]
    extra = r[11:17]
    rel = "-" if k == "alone" or p not in alone else "%+.0f %%" % (100 * (float(ate) / alone[p] - 1))
    print("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.4f | %s | %s |" % (
        p, names.get(k, k), poses, p50, p90, p99, mx, late, dropped, resets, float(ate), rel,
        " | ".join(extra)))
PY
