#!/usr/bin/env bash
# The viewer's TypeScript tests (web/test, vitest), the decoder among them against the
# tile frames the C++ encoder wrote (web/test/FIXTURE.md) into FIXTURE_DIR.
# usage: web_decoder.sh WEB_DIR FIXTURE_DIR
# Exit 77 (skipped) only when web/node_modules is missing; a missing fixture fails.
set -euo pipefail
web=$1
fixture=$(realpath -m "$2")  # absolute: the tests run in WEB_DIR
[ -d "$web/node_modules/vitest" ] || { echo "SKIP: no $web/node_modules (npm ci in web/)"; exit 77; }
cd "$web"
RMGS_VIEWER_FIXTURE_DIR=$fixture exec node node_modules/vitest/vitest.mjs run --reporter=verbose
