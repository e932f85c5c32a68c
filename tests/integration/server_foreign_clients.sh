#!/usr/bin/env bash
# rmgs-server seen from clients nobody on the project wrote (issue 18): curl asks the
# viewer port for files outside the web root (the token file among them) in every spelling,
# and Python's grpcio, with no generated code, sends the Slam service bytes that do not
# parse. Nothing outside the web root is served, nothing undecodable is answered OK, and no
# error names a server path.
# usage: server_foreign_clients.sh BIN_DIR WORK_DIR SOURCE_DIR
set -euo pipefail
bin=$1 work=$2 src=$3
/usr/bin/python3 -c "import grpc" 2>/dev/null || { echo "SKIP: /usr/bin/python3 cannot import grpc (Debian python3-grpcio)"; exit 77; }
rm -rf "$work" && mkdir -p "$work/web/assets"
echo '<!doctype html><title>RMGS</title>' > "$work/web/index.html"
echo 'console.log(1)' > "$work/web/assets/app.js"
token="foreign-$RANDOM$RANDOM"
echo "$token" > "$work/token"
ln -s "$work/token" "$work/web/token-link"
source "$(dirname "$0")/server_lib.sh"
start_server "$bin" "$work" --token-file "$work/token" --web-root "$work/web"
echo "server at grpc=$addr http=$http_addr"

# --path-as-is: curl sends the path as written (it would squash "/../" itself otherwise).
fetch() { curl -s --path-as-is -o "$work/body" -w '%{http_code}' "http://$http_addr$1"; }
[ "$(fetch /assets/app.js)" = 200 ] || { echo "FAIL: the app's own file is not served"; exit 1; }
tokfile=$work/token
enc=${tokfile//\//%2F}
for path in "/$tokfile" "//$tokfile" "///$tokfile" "/$enc" "/%2F${tokfile:1}" "//etc/hostname" \
    "/../token" "/assets/../../token" "/%2e%2e/token" "/assets/%2E%2E/%2e%2e/token" \
    "/assets/..%2F..%2Ftoken" "/assets%5C..%5C..%5Ctoken" "/index.html%00.js" \
    "/token-link" "/.%2e/token" "/assets/./../index.html"; do
  for q in "" "?token=$token"; do
    code=$(fetch "$path$q")
    if [ "$code" != 404 ] || grep -q "$token" "$work/body"; then
      echo "FAIL: GET $path$q answered $code: $(head -c 200 "$work/body")"; exit 1
    fi
  done
done
echo "curl: 32 hostile paths refused with 404, the token never served"

/usr/bin/python3 "$src/tests/integration/foreign_grpc_client.py" "$addr" "$token" "$work/data" "$work/web"
stop_server
echo "OK: no file outside the web root, no OK for undecodable input, no server path in errors"
