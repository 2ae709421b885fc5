#!/usr/bin/env bash
# Every test of the project, in one command (the README's test command; .ci/run calls it):
# the Rust tests in release mode (the physics tests run real simulations), then the suites that
# need more than cargo, each a script of its own beside the code it tests (python/test.sh: the
# Python package, pytest in a virtual environment under target/; viewer/test.sh: the replay
# page of `talus view` in headless Chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --release --locked
bash python/test.sh
bash viewer/test.sh
