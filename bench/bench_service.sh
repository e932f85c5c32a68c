#!/usr/bin/env bash
# The service's figures as markdown tables:
#   1. small_loop through gRPC (rmgs-server + rmgs-upload, unpaced) against `rmgs run`
#      offline with the same settings (front-end livo, --rate max, N refinement
#      iterations): ATE (rmgs-eval ate against groundtruth.tum), held-out PSNR / SSIM,
#      Gaussians, optimizer iterations, wall time, peak RSS; each run --repeat times so the
#      run-to-run noise shows;
#   2. ingest throughput over loopback (rmgs-upload --rate max, its throughput line):
#      packets/s, MiB/s and × the recorded pace (= sensor seconds / streaming wall
#      seconds) for a full livo session (pipeline bound), a tracking-only lio session,
#      and raw ingest (a server whose ingest queue holds the whole bag, so the pipeline
#      never holds the stream: gRPC transport, proto decoding and validation only);
#      also --repeat times.
# usage: bench/bench_service.sh [--data DIR] [--bin DIR] [--out DIR] [--refine-iters N]
#                               [--repeat N] [--only 1,2]
# small_loop is generated into DATA/small_loop when missing (rmgs-sim). Every run's
# outputs (server data dirs with session reports, offline outputs, logs) stay under OUT
# (default build/bench_service). The refinement budget is an iteration count, not seconds,
# so it does not depend on the machine's load; the live iterations (the optimizer trains
# while the stream runs) and every wall time do.
set -euo pipefail
data=data
bin=build/bin
out=build/bench_service
refine_iters=300
repeat=2
only=1,2
while [ $# -gt 0 ]; do
  case $1 in
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --refine-iters) refine_iters=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    -h|--help) sed -n 2,20p "$0"; exit 0 ;;
    *) echo "bench_service.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs-server rmgs-upload rmgs rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "bench_service.sh: $bin/$t not built" >&2; exit 1; }
done
rm -rf "$out" && mkdir -p "$out"
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "Service benchmark on $cpu, $(nproc) threads, CPU render backend;" \
  "load average at start $(cut -d' ' -f1-3 /proc/loadavg)"
echo

gen() {  # gen PRESET DIR: the simulated dataset, with its held-out views declared
  local preset=$1 dir=$2
  local f
  for f in "$preset.bag" dataset.yaml sensors.yaml groundtruth.tum held_out.txt; do
    if [ ! -s "$dir/$f" ]; then
      echo "generating $dir ($preset; $f was missing)" >&2
      rm -rf "$dir"
      "$bin/rmgs-sim" --preset "$preset" --out "$dir" > /dev/null 2>&1
      break
    fi
  done
  grep -q '^evaluation:' "$dir/dataset.yaml" ||
    printf 'evaluation:\n  held_out_stamps: held_out.txt\n' >> "$dir/dataset.yaml"
}

# field JSON KEY...: a value from report.json (python3, no jq on a bare machine).
field() {
  python3 -c "import json,sys; j=json.load(open(sys.argv[1]))
for k in sys.argv[2:]: j=j[k]
print(j)" "$@"
}

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

server_pid=
server_addr=
# start_server NAME [ARGS...]: rmgs-server on a free loopback port, data in OUT/NAME.
start_server() {
  local name=$1; shift
  "$bin/rmgs-server" --grpc-port 0 --http-port 0 --data-dir "$out/$name" --log-level warn "$@" \
    > "$out/$name.server.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 100); do
    grep -q '^listening grpc=' "$out/$name.server.log" && break
    kill -0 $server_pid 2>/dev/null ||
      { cat "$out/$name.server.log" >&2; echo "bench_service.sh: rmgs-server exited" >&2; exit 1; }
    sleep 0.1
  done
  server_addr=$(sed -n 's/^listening grpc=//p' "$out/$name.server.log")
  [ -n "$server_addr" ] || { echo "bench_service.sh: no listening line" >&2; exit 1; }
}
stop_server() {
  [ -n "$server_pid" ] || return 0
  kill -TERM $server_pid
  wait $server_pid || { echo "bench_service.sh: rmgs-server did not exit cleanly" >&2; exit 1; }
  server_pid=
}
trap '[ -z "$server_pid" ] || kill -9 $server_pid 2>/dev/null || true' EXIT

# upload LOG BAG DIR ARGS...: rmgs-upload to the running server; fails loudly.
upload() {
  local log=$1 bag=$2 dir=$3; shift 3
  "$bin/rmgs-upload" "$bag" --server "$server_addr" --dataset "$dir/dataset.yaml" \
    --sensors "$dir/sensors.yaml" --rate max "$@" > "$log" 2>&1 ||
    { echo "bench_service.sh: rmgs-upload failed, see $log" >&2; tail -5 "$log" >&2; exit 1; }
  tail -1 "$log" | grep -q 'rejected=0$' ||
    { echo "bench_service.sh: rejected packets: $(tail -1 "$log")" >&2; exit 1; }
}

. "$(dirname "$0")/preset_data.sh"
ate() { ate_m "$bin" "$1" "$2"; }  # ate GT EST: metres (preset_data.sh)

sl="$data/small_loop"
gen small_loop "$sl"
bag="$sl/small_loop.bag"
secs=$(python3 -c "import json,sys; print('%.0f' % json.load(open(sys.argv[1]))['duration_s'])" \
  "$sl/manifest.json" 2>/dev/null || echo "?")

if [[ ",$only," == *,1,* ]]; then
  echo "### small_loop (${secs} s): gRPC session vs offline \`rmgs run\`, livo, unpaced, ${refine_iters} refinement iterations"
  echo
  echo "| path | run | ATE RMSE m | PSNR dB | SSIM | PSNR exposure-aligned | Gaussians | live + refine iterations | wall s | peak RSS MiB |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  : > "$out/table1.tsv"
  row() {  # row PATH RUN REPORT TRAJ WALL: one table row; KEY ATE PSNR SSIM to table1.tsv
    local r=$3 a p q
    a=$(ate "$sl/groundtruth.tum" "$4")
    p=$(field "$r" heldout psnr_mean)
    q=$(field "$r" heldout ssim_mean)
    printf '| %s | %s | %.4f | %.2f | %.4f | %.2f | %s | %s + %s | %s | %.0f |\n' "$1" "$2" \
      "$a" "$p" "$q" "$(field "$r" heldout psnr_aligned_mean)" \
      "$(field "$r" optimizer gaussians)" "$(field "$r" optimizer live_iterations)" \
      "$(field "$r" optimizer refine_iterations)" "$5" "$(field "$r" timing peak_rss_mib)"
    printf '%s\t%s\t%s\t%s\n' "${1%% *}" "$a" "$p" "$q" >> "$out/table1.tsv"
  }
  for i in $(seq 1 "$repeat"); do
    start_server "grpc_$i"
    t0=$(now)
    upload "$out/grpc_$i.upload.log" "$bag" "$sl" --refine-iters "$refine_iters"
    wall=$(elapsed "$t0")
    sid=$(tail -1 "$out/grpc_$i.upload.log" | sed -n 's/^session=\([^ ]*\) .*/\1/p')
    stop_server
    d="$out/grpc_$i/sessions/$sid"
    row "gRPC (rmgs-server + rmgs-upload)" "$i" "$d/report.json" "$d/trajectory.tum" "$wall"

    t0=$(now)
    "$bin/rmgs" run "$bag" --dataset "$sl/dataset.yaml" --sensors "$sl/sensors.yaml" \
      --out "$out/offline_$i" --rate max --refine-iters "$refine_iters" --log-level warn \
      > "$out/offline_$i.log" 2>&1 ||
      { echo "bench_service.sh: rmgs run failed, see $out/offline_$i.log" >&2; tail -5 "$out/offline_$i.log" >&2; exit 1; }
    wall=$(elapsed "$t0")
    row "offline (rmgs run)" "$i" "$out/offline_$i/report.json" "$out/offline_$i/trajectory.tum" "$wall"
  done
  echo
  awk -F'\t' '
    { k = $1; n[k]++; a[k] += $2; p[k] += $3; s[k] += $4
      if (!(k in pmin) || $3 < pmin[k]) pmin[k] = $3
      if (!(k in pmax) || $3 > pmax[k]) pmax[k] = $3
      if (!(k in amin) || $2 < amin[k]) amin[k] = $2
      if (!(k in amax) || $2 > amax[k]) amax[k] = $2 }
    END {
      g = "gRPC"; o = "offline"
      printf "Means over %d run(s): gRPC ATE %.4f m, PSNR %.2f dB, SSIM %.4f; offline ATE %.4f m, PSNR %.2f dB, SSIM %.4f; gRPC - offline: ATE %+.4f m, PSNR %+.2f dB, SSIM %+.4f.\n",
        n[g], a[g] / n[g], p[g] / n[g], s[g] / n[g], a[o] / n[o], p[o] / n[o], s[o] / n[o],
        a[g] / n[g] - a[o] / n[o], p[g] / n[g] - p[o] / n[o], s[g] / n[g] - s[o] / n[o]
      printf "Run-to-run spread: gRPC PSNR %.2f dB, ATE %.4f m; offline PSNR %.2f dB, ATE %.4f m (max - min).\n",
        pmax[g] - pmin[g], amax[g] - amin[g], pmax[o] - pmin[o], amax[o] - amin[o]
    }' "$out/table1.tsv"
  echo
fi

if [[ ",$only," == *,2,* ]]; then
  bag_bytes=$(stat -c %s "$bag")
  # The sensor seconds come from rmgs-upload's throughput line (first to last stamp).
  echo "### Ingest over loopback, small_loop (${secs} s), rmgs-upload --rate max"
  echo
  echo "| session | packets | MiB sent | streaming wall s | held by server s | packets/s | MiB/s | × recorded pace | client MiB/s when not held |"
  echo "|---|---|---|---|---|---|---|---|---|"
  tp_row() {  # tp_row LABEL LOG
    local tp
    tp=$(grep '^throughput:' "$2") || { echo "bench_service.sh: no throughput line in $2" >&2; exit 1; }
    v() { sed -n "s/.* $1=\([0-9.]*\).*/\1/p" <<< "$tp"; }
    printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$1" "$(v packets)" "$(v mib)" \
      "$(v wall_s)" "$(v blocked_s)" "$(v packets_per_s)" "$(v mib_per_s)" "$(v x_real_time)" \
      "$(v unblocked_mib_per_s)"
    sensor_s=$(v sensor_s)
  }
  for i in $(seq 1 "$repeat"); do
    start_server "ingest_$i"
    upload "$out/ingest_livo_$i.upload.log" "$bag" "$sl" --mode livo --refine-iters 1
    tp_row "full livo session (pipeline bound), run $i" "$out/ingest_livo_$i.upload.log"
    upload "$out/ingest_lio_$i.upload.log" "$bag" "$sl" --mode lio --refine-iters 1
    tp_row "tracking-only lio session, run $i" "$out/ingest_lio_$i.upload.log"
    stop_server
    # Raw ingest: the ingest queue takes every packet of the bag, so nothing waits on the
    # pipeline while streaming (lio, so the front-end thread competes least for the CPU).
    packets=$(sed -n 's/^throughput: packets=\([0-9]*\).*/\1/p' "$out/ingest_lio_$i.upload.log")
    printf 'server:\n  ingest_capacity: %d\n' $(( packets + 1000 )) > "$out/raw_ingest.yaml"
    start_server "raw_$i" --config "$out/raw_ingest.yaml"
    upload "$out/ingest_raw_$i.upload.log" "$bag" "$sl" --mode lio --refine-iters 1
    tp_row "raw ingest (lio, ingest queue holds the whole bag), run $i" "$out/ingest_raw_$i.upload.log"
    stop_server
  done
  echo
  awk -v b="$bag_bytes" -v s="$sensor_s" 'BEGIN {
    printf "Recorded data rate: the bag holds %.1f MiB over %.2f s of sensor time = %.2f MiB/s; × recorded pace is sensor seconds over streaming wall seconds (the wire carries more bytes than the bag, which is lz4-compressed with 19 B Livox points; protobuf LiDAR records are 24 B, uncompressed). Streaming wall: first packet read to the server'"'"'s answer to the half-close.\n",
      b / 1048576, s, b / 1048576 / s }'
  echo
fi
echo "load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
