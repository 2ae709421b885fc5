#!/usr/bin/env bash
# The browser test of `talus view` (docs/viewer.md): builds the viewer's script (npm), builds
# talus with it embedded, makes a small real run (48 bricks, about a second) and replays it in
# headless Chromium (viewer/test/browser.mjs). Needs Node.js with npm and Chromium: without
# them this fails in CI (CI=true) and is skipped, loudly, elsewhere.
# SHOT=file.png keeps the test's last screenshot; CHROMIUM overrides /usr/bin/chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
skip() {
    if [ "${CI:-}" = true ]; then
        echo "viewer/test.sh: FAILED: $1 (the browser test is required in CI)" >&2
        exit 1
    fi
    echo "!!!!!!!! viewer/test.sh: SKIPPED, the viewer is NOT tested: $1 !!!!!!!!" >&2
    exit 0
}
command -v npm >/dev/null && command -v node >/dev/null || skip "no Node.js/npm on PATH"
export CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
[ -x "$CHROMIUM" ] || skip "no Chromium at $CHROMIUM (apt-get install chromium)"

(cd viewer && npm ci --no-audit --no-fund --loglevel=error && npm run --silent build)
cargo build --release --locked --bin talus
talus="${CARGO_TARGET_DIR:-target}/release/talus"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$talus" run viewer/test/small-run.ron --out "$tmp/run" --quiet
node viewer/test/browser.mjs "$talus" "$tmp/run" ${SHOT:+"$SHOT"}
