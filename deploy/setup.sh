#!/usr/bin/env bash
# Installs every Debian package RMGS needs to build, test and run. Idempotent: when all
# packages are present it only checks and returns in about a second.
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
  # viewer HTTP/WebSocket
  libboost-dev libboost-system-dev
  # ROS1 bags (C++ reading/writing; Python for the interop test)
  librosbag-dev libsensor-msgs-dev pluginlib-dev libclass-loader-dev
  python3-rosbag python3-sensor-msgs
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # the libFuzzer target of the sensor decoder (tests/fuzz; skipped without them)
  clang libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} Debian packages are installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
