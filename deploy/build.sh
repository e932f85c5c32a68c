#!/usr/bin/env bash
# Configures and builds RMGS into build/ (Release, ccache), then the web viewer into
# web/dist (the server's default web root; the viewer tests need it). Extra arguments go
# to cmake configure, e.g. deploy/build.sh -DRMGS_WITH_CUDA=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${RMGS_BUILD_DIR:-build}
JOBS=${RMGS_JOBS:-$(nproc)}
if command -v ninja >/dev/null && [ ! -f "$BUILD_DIR/Makefile" ]; then GEN=(-G Ninja); else GEN=(); fi
cmake -S . -B "$BUILD_DIR" "${GEN[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
if [ -f web/node_modules/.package-lock.json ]; then
  (cd web && npm run build --silent)
else
  echo "build: web/node_modules missing (deploy/setup.sh installs it); web/dist not built"
fi
