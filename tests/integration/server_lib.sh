# Sourced by the server integration tests: start_server BIN WORK [rmgs-server args] starts
# rmgs-server on a free loopback port with WORK/data as its data dir, waits for its
# `listening grpc=` line and sets $pid, $addr and $http_addr (the viewer, also on a free
# port); an EXIT trap kills it if the test fails.
# stop_server: SIGTERM, and the exit status must be 0.
start_server() {
  local bin=$1 work=$2
  shift 2
  "$bin/rmgs-server" --grpc-port 0 --http-port 0 --data-dir "$work/data" "$@" > "$work/server.log" 2>&1 &
  pid=$!
  trap 'kill -9 $pid 2>/dev/null || true' EXIT
  wait_listening "$work"
}

# wait_listening WORK: waits (10 s at most) for the server $pid to print its listening
# lines into WORK/server.log and sets $addr and $http_addr; fails if it exits first.
wait_listening() {
  local work=$1
  for _ in $(seq 1 100); do
    grep -q '^listening grpc=' "$work/server.log" && break
    kill -0 $pid 2>/dev/null || { cat "$work/server.log"; echo "FAIL: server exited"; exit 1; }
    sleep 0.1
  done
  addr=$(sed -n 's/^listening grpc=//p' "$work/server.log")
  http_addr=$(sed -n 's/^listening http=//p' "$work/server.log")
  [ -n "$addr" ] || { cat "$work/server.log"; echo "FAIL: no listening line"; exit 1; }
}

stop_server() {
  local rc=0
  kill -TERM $pid
  wait $pid || rc=$?
  trap - EXIT
  [ "$rc" = 0 ] || { tail -5 "$work/server.log"; echo "FAIL: server exit status $rc after SIGTERM"; exit 1; }
}
