#!/usr/bin/env bash
# The Python package's tests: a virtual environment under target/ (kept between runs), maturin,
# pytest, numpy and pandas from PyPI, the package built in release mode into it (sharing the
# workspace's target folder, so the Rust crates already built for the tests are reused), then
# pytest. Needs python3 (>= 3.9) with its venv module.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
python=${PYTHON:-python3}
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9,<2" pytest numpy pandas matplotlib
# `maturin develop` installs into the active virtual environment.
export VIRTUAL_ENV="$PWD/$venv"
"$venv/bin/maturin" develop --release --locked --manifest-path python/Cargo.toml --quiet
"$venv/bin/python" -m pytest -q python/tests "$@"
