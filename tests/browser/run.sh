#!/usr/bin/env bash
# Builds the browser app (web/, npm install when needed) and runs the browser tests against
# the given polychrome binary:  tests/browser/run.sh build/polychrome
# Needs node >= 18 and Debian's chromium (/usr/bin/chromium, or $CHROMIUM).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$root/build/polychrome}
[ -x "$bin" ] || { echo "tests/browser/run.sh: no polychrome binary at $bin" >&2; exit 1; }
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
cd "$root/web"
if [ ! -d node_modules/three ] || [ ! -d node_modules/playwright-core ] || [ ! -d node_modules/esbuild ]; then
  npm ci --no-audit --no-fund --loglevel=error
fi
npm run --silent build
cd "$root"
POLYCHROME_BINARY="$bin" POLYCHROME_WEB_DIR="$root/web/dist" \
  node --test --test-reporter=spec --test-timeout=1200000 tests/browser/
