#!/usr/bin/env bash
# A short libFuzzer run of a fuzz target from a copy of its committed corpus (ctest
# fuzz.sensor_packets_run). The copy, new inputs and any crash-* reproducer stay in WORK_DIR,
# so the source tree is never written. Fails on any crash, leak, timeout or sanitizer report.
#   run_fuzz.sh FUZZER CORPUS_DIR WORK_DIR [SECONDS] [extra libFuzzer options...]
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 FUZZER CORPUS_DIR WORK_DIR [SECONDS] [libFuzzer options...]" >&2
  exit 2
fi
fuzzer=$1 corpus=$2 work=$3 seconds=${4:-20}
shift $(($# < 4 ? $# : 4))
[ -x "$fuzzer" ] || { echo "run_fuzz: $fuzzer is not built" >&2; exit 2; }
[ -d "$corpus" ] || { echo "run_fuzz: no corpus at $corpus" >&2; exit 2; }

rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts"
cp "$corpus"/* "$work/corpus/"
# Symbolized reports; leaks are bugs too (a decoder runs for the life of a session).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# -max_len: room for a LiDAR scan of ~2700 points at stride 24, enough to reach every
# check; -timeout: one input taking seconds is a bug (nothing here is super-linear).
status=0
"$fuzzer" "$work/corpus" \
  -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$@" 2>&1 | tail -n 150 || status=$?
# With pipefail, status is the fuzzer's exit code (tail does not fail).
if [ "$status" -ne 0 ] || compgen -G "$work/artifacts/*" >/dev/null; then
  echo "run_fuzz: FAILED (exit $status); reproducers in $work/artifacts:" >&2
  ls -l "$work/artifacts" >&2
  echo "replay one with: $fuzzer <file>" >&2
  exit 1
fi
echo "run_fuzz: no findings in ${seconds}s ($(ls "$work/corpus" | wc -l) inputs in the corpus)"
