#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
deploy/setup.sh
deploy/build.sh "$@"
BUILD_DIR=${RMGS_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${RMGS_JOBS:-$(nproc)}" --timeout 600
echo "test.sh: all tests passed in $(( $(date +%s) - start )) s"
