#!/usr/bin/env bash
# Installs every Debian package RMGS needs to build, test and run, then the web viewer's npm
# packages (web/, `npm ci` from the committed lockfile). Idempotent: when everything is
# present it only checks and returns in about a second.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config clang-format git
  # core, sensors, config, logging
  libeigen3-dev libyaml-cpp-dev libspdlog-dev libfmt-dev libtbb-dev nlohmann-json3-dev
  # wire contract
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  # images, point clouds, optimization, storage, compression
  libopencv-dev libpcl-dev libceres-dev libsqlite3-dev libzstd-dev
  # feed-forward model runner (OpenCV DNN) and its test's generated ONNX graph (brings numpy)
  libopencv-dnn-dev python3-onnx
  # simulator ray casting
  libembree-dev
  # viewer HTTP/WebSocket; fibers of the CUDA emulation (cuda/emulation, tests)
  libboost-dev libboost-system-dev libboost-context-dev
  # ROS1 bags (C++ reading/writing; Python for the interop test)
  librosbag-dev libsensor-msgs-dev pluginlib-dev libclass-loader-dev
  python3-rosbag python3-sensor-msgs
  # a gRPC client that is not ours (integration.server_foreign_clients); curl for the viewer
  python3-grpcio curl
  # the config tests' PyYAML-written YAML
  python3-yaml
  # tests and benchmarks; python3 for the integration scripts' checks, jq for the bench
  # scripts' JSON (bench_realism.sh, bench_mapping.sh, bench_service.sh)
  libgtest-dev libgmock-dev libbenchmark-dev python3 jq
  # the browser viewer's end-to-end test (headless, SwiftShader WebGL2)
  chromium
  # the libFuzzer targets (tests/fuzz; skipped without them)
  clang libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# node and npm for web/: Debian's packages only when there is no node at all, so that a
# newer node from elsewhere (NodeSource, which bundles npm) is left alone.
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} Debian packages are installed"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "setup: done"
fi

# The viewer's npm packages, again when package-lock.json is newer than the install
# (npm writes node_modules/.package-lock.json). Vite 8 needs node >= 20.19.
web="$(dirname "$0")/../web"
if ! node -e 'const [a,b]=process.versions.node.split(".").map(Number); process.exit(a>20||(a===20&&b>=19)?0:1)'; then
  echo "setup: WARNING: node $(node --version) is older than 20.19; web/ is not installed and its tests skip"
elif [ ! -f "$web/node_modules/.package-lock.json" ] || [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
  echo "setup: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
else
  echo "setup: web/node_modules is up to date"
fi
