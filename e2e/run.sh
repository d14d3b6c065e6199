#!/usr/bin/env bash
# The studio's end-to-end test: builds helplab in release and runs e2e/studio.test.mjs,
# e2e/a11y.test.mjs (the pages' accessibility, with a server of its own) and e2e/online.test.mjs
# (an online study through its study link, with a server of its own) with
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
# One file at a time (each starts its own server and Chromium; timing matters on 2 cores).
exec node --test --test-concurrency=1 --test-reporter=spec studio.test.mjs a11y.test.mjs online.test.mjs
