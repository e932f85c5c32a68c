#!/usr/bin/env bash
# Overload: a client streaming as fast as it can read (rmgs-upload --rate max) into a
# session whose pipeline is slower must be slowed down, not buffered. A simulated
# LiDAR-IMU walk (no camera: a tracking-only session, whose own state stays small, so the
# server's memory shows what it buffers) is streamed unpaced while the server's VmRSS is
# sampled every 0.2 s and rmgs-watch records the queue depths. Asserts:
#   - the server stays alive through the upload and exits 0 on SIGTERM afterwards;
#   - memory is bounded: peak RSS over idle stays below 2/3 of the bag's size (buffering
#     the stream costs more than the bag: the wire carries ~1.5x its bytes; measured on
#     the 2-core VM: +85..114 MiB bounded, +454 MiB with an ingest queue that holds the
#     whole 335 MiB bag), and it plateaus: the second half of the streaming phase adds
#     less than 1/8 of the bytes sent in it (2-10 MiB bounded, 231 MiB buffering);
#   - the client was slowed to the pipeline's pace: rmgs-upload's throughput line shows it
#     held by the server for >= 30 % of the streaming wall time, the streaming phase lasted
#     >= 60 % of the session's processing time (a server that buffers takes the stream at
#     gRPC's pace and processes long after), and the watched ingest queue reached its
#     capacity (never beyond);
#   - the session finishes with rejected=0 and the frames of the whole stream.
# usage: server_overload.sh BIN_DIR WORK_DIR [DURATION_S]
#   DURATION_S: the simulated stream (default 90 s, a 335 MiB bag; the memory bound needs
#   >= 60 s so that the bag dwarfs the tracker's own ~100 MiB).
# OVERLOAD_SERVER_CONFIG=FILE passes --config FILE to rmgs-server (e.g. a huge
# server.ingest_capacity, to check that this test fails for a server that buffers).
set -euo pipefail
bin=$1
work=$2
duration=${3:-90}
rm -rf "$work" && mkdir -p "$work"
t_start=$(date +%s.%N)

# Without images the generated dataset.yaml declares only the LiDAR and IMU topics.
"$bin/rmgs-sim" --preset small_loop --duration "$duration" --no-camera --out "$work/sim" \
  > "$work/sim.log" 2>&1 || { tail -5 "$work/sim.log"; echo "FAIL: rmgs-sim"; exit 1; }
bag="$work/sim/small_loop.bag"
bag_kib=$(( $(stat -c %s "$bag") / 1024 ))

server_args=(--grpc-port 0 --http-port 0 --data-dir "$work/data")
[ -n "${OVERLOAD_SERVER_CONFIG:-}" ] && server_args+=(--config "$OVERLOAD_SERVER_CONFIG")
"$bin/rmgs-server" "${server_args[@]}" > "$work/server.log" 2>&1 &
pid=$!
sampler=
upload=
watch=
cleanup() {
  for p in $watch $upload $sampler; do kill "$p" 2>/dev/null || true; done
  kill -9 $pid 2>/dev/null || true
}
trap cleanup EXIT
source "$(dirname "$0")/server_lib.sh"
wait_listening "$work"
rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true; }
sleep 0.5
idle_kib=$(rss_kib)
echo "server at $addr, idle RSS $((idle_kib / 1024)) MiB; bag $((bag_kib / 1024)) MiB, ${duration} s"

# Sampler: "epoch_seconds rss_kib phase" every 0.2 s until WORK/stop exists; phase s while
# streaming, f once rmgs-upload printed its throughput line (streaming over); "dead" if
# the server is gone.
(
  while [ ! -e "$work/stop" ]; do
    r=$(rss_kib)
    if [ -z "$r" ]; then echo "$EPOCHREALTIME 0 dead"; break; fi
    phase=s
    grep -q '^throughput:' "$work/upload.log" 2>/dev/null && phase=f
    echo "$EPOCHREALTIME $r $phase"
    sleep 0.2
  done
) > "$work/rss.txt" &
sampler=$!

"$bin/rmgs-upload" "$bag" --server "$addr" --dataset "$work/sim/dataset.yaml" \
  --sensors "$work/sim/sensors.yaml" --rate max --refine-iters 1 \
  > "$work/upload.log" 2> "$work/upload.err" &
upload=$!
# rmgs-watch on the session (its id is on the upload's first line, flushed at once).
for _ in $(seq 1 100); do
  sid=$(sed -n 's/.*: session \(ses-[0-9]*\),.*/\1/p' "$work/upload.log")
  [ -n "$sid" ] && break
  kill -0 $upload 2>/dev/null || break
  sleep 0.05
done
[ -n "${sid:-}" ] || { cat "$work/upload.log" "$work/upload.err"; echo "FAIL: upload did not start a session"; exit 1; }
"$bin/rmgs-watch" --server "$addr" "$sid" > "$work/watch.log" 2>&1 &
watch=$!

upload_rc=0
wait $upload || upload_rc=$?
upload=
sleep 0.3
touch "$work/stop"
wait $sampler 2>/dev/null || true
sampler=
wait $watch 2>/dev/null || true
watch=

grep -q ' dead$' "$work/rss.txt" && { tail -20 "$work/server.log"; echo "FAIL: the server died during the upload"; exit 1; }
kill -0 $pid 2>/dev/null || { tail -20 "$work/server.log"; echo "FAIL: the server is gone after the upload"; exit 1; }
[ "$upload_rc" = 0 ] || { tail -20 "$work/upload.log" "$work/upload.err"; echo "FAIL: upload exit status $upload_rc"; exit 1; }

last=$(tail -1 "$work/upload.log")
echo "upload: $last"
[[ "$last" =~ ^session=ses-[0-9]+\ map=map-[0-9]+\ frames=([0-9]+)\ rejected=0$ ]] ||
  { echo "FAIL: last line: $last"; exit 1; }
frames=${BASH_REMATCH[1]}
min_frames=$(( duration * 10 * 9 / 10 ))
[ "$frames" -ge "$min_frames" ] || { echo "FAIL: $frames frames, expected >= $min_frames"; exit 1; }

tp=$(grep '^throughput:' "$work/upload.log") || { cat "$work/upload.log"; echo "FAIL: no throughput line"; exit 1; }
echo "$tp"
tpv() { sed -n "s/.* $1=\([0-9.]*\).*/\1/p" <<< "$tp"; }
wall_s=$(tpv wall_s)
blocked_s=$(tpv blocked_s)
mib=$(tpv mib)
rate=$(tpv mib_per_s)
unblocked=$(tpv unblocked_mib_per_s)

# Memory over the streaming phase (the samples before the throughput line appeared).
read -r n peak_kib first_half_kib second_half_kib <<< "$(awk '
  BEGIN { n = 0; peak = 0; a = 0; b = 0 }
  $3 == "s" { t[n] = $1 + 0; r[n] = $2 + 0; n++ }
  END {
    if (n < 4) { print n, 0, 0, 0; exit }
    mid = t[0] + (t[n - 1] - t[0]) / 2
    for (i = 0; i < n; i++) {
      if (r[i] > peak) peak = r[i]
      if (t[i] <= mid) { if (r[i] > a) a = r[i] } else { if (r[i] > b) b = r[i] }
    }
    print n, peak, a, b
  }' "$work/rss.txt")"
[ "$n" -ge 4 ] || { cat "$work/rss.txt"; echo "FAIL: only $n RSS samples while streaming"; exit 1; }
all_peak_kib=$(awk '$2 > p { p = $2 } END { print p }' "$work/rss.txt")
growth_kib=$(( all_peak_kib - idle_kib ))  # over the whole upload, streaming or not
late_kib=$(( second_half_kib > first_half_kib ? second_half_kib - first_half_kib : 0 ))
mib_kib=$(awk -v m="$mib" 'BEGIN { printf "%d", m * 1024 }')
printf 'server RSS: idle %d MiB, peak %d MiB (+%d MiB) during the upload, %d MiB while streaming (%d samples)\n' \
  $((idle_kib / 1024)) $((all_peak_kib / 1024)) $((growth_kib / 1024)) $((peak_kib / 1024)) "$n"
printf 'bag %d MiB, sent %.1f MiB; second half of the streaming phase added %d MiB\n' \
  $((bag_kib / 1024)) "$mib" $((late_kib / 1024))
[ "$growth_kib" -lt $(( bag_kib * 2 / 3 )) ] ||
  { echo "FAIL: server RSS grew by $((growth_kib / 1024)) MiB, not below 2/3 of the bag ($((bag_kib * 2 / 3 / 1024)) MiB): it buffers"; exit 1; }
[ "$late_kib" -lt $(( mib_kib / 16 )) ] ||
  { echo "FAIL: server RSS grew by $((late_kib / 1024)) MiB in the second half of the stream (bound $((mib_kib / 16384)) MiB, 1/8 of what was sent in it): it buffers"; exit 1; }

# Backpressure: the client was held, and the ingest queue was full (never beyond).
printf 'streaming: %.2f s wall, %.2f s held by the server; %.1f MiB/s sent, %.1f MiB/s while not held\n' \
  "$wall_s" "$blocked_s" "$rate" "$unblocked"
awk -v w="$wall_s" -v b="$blocked_s" 'BEGIN { exit !(w > 0 && b >= 0.3 * w) }' ||
  { echo "FAIL: the client waited $blocked_s s of $wall_s s streaming (< 30 %): no backpressure"; exit 1; }
processing_s=$(sed -n 's/^processing time *\([0-9.]*\) s$/\1/p' "$work/upload.log")
[ -n "$processing_s" ] || { cat "$work/upload.log"; echo "FAIL: no processing time in the report"; exit 1; }
echo "session processing time ${processing_s} s (first packet to finished); streaming took $wall_s s of it"
awk -v w="$wall_s" -v p="$processing_s" 'BEGIN { exit !(w >= 0.6 * p) }' ||
  { echo "FAIL: streaming took $wall_s s, under 60 % of the session's $processing_s s: the server took the data faster than its pipeline"; exit 1; }
read -r full over max_depth cap <<< "$(sed -n 's/.* queues ingest \([0-9]*\)\/\([0-9]*\).*/\1 \2/p' "$work/watch.log" |
  awk '{ if ($1 >= $2) f++; if ($1 > $2) o++; if ($1 > m) m = $1; c = $2 } END { print f + 0, o + 0, m + 0, c + 0 }')"
echo "watch: ingest queue max depth $max_depth/$cap, at capacity in $full update(s)"
[ "$cap" -gt 0 ] || { cat "$work/watch.log"; echo "FAIL: rmgs-watch showed no ingest queue"; exit 1; }
[ "$over" = 0 ] || { echo "FAIL: the ingest queue went beyond its capacity"; exit 1; }
[ "$full" -ge 1 ] || { echo "FAIL: the ingest queue never reached its capacity ($max_depth/$cap)"; exit 1; }

kill -TERM $pid
rc=0
wait $pid || rc=$?
trap - EXIT
[ "$rc" = 0 ] || { tail -5 "$work/server.log"; echo "FAIL: server exit status $rc after SIGTERM"; exit 1; }
rm -f "$bag"  # the logs stay; the bag is regenerated on the next run
printf 'OK: overloaded server stayed alive and bounded (+%d MiB for a %d MiB bag), client held %.0f %% of %.1f s (%.1f s total)\n' \
  $((growth_kib / 1024)) $((bag_kib / 1024)) "$(awk -v w="$wall_s" -v b="$blocked_s" 'BEGIN { print 100 * b / w }')" \
  "$wall_s" "$(awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')"
