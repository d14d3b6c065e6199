#!/usr/bin/env bash
# The studio's end-to-end test: builds helplab in release and runs e2e/studio.test.mjs with
# node --test (it starts `helplab serve` on a free loopback port, drives each study's page in
# headless Chromium, stops the server and checks the database through `helplab sessions`).
# Needs Node 20+, `npm ci` done in e2e/, and Chromium at $CHROMIUM (default /usr/bin/chromium).
# Keep the screenshots with E2E_SHOTS=DIR.
set -euo pipefail
cd "$(dirname "$0")"
root="$(cd .. && pwd)"

chromium="${CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$chromium" ]; then
  echo "e2e: no Chromium at $chromium (apt-get install chromium, or set CHROMIUM)" >&2
  exit 1
fi
if [ ! -d node_modules/playwright-core ]; then
  echo "e2e: run 'npm ci' in e2e/ first" >&2
  exit 1
fi

cargo build --release -q -p helplab --manifest-path "$root/Cargo.toml"
export HELPLAB="${HELPLAB:-$root/target/release/helplab}"
export CHROMIUM="$chromium"
exec node --test --test-reporter=spec studio.test.mjs
