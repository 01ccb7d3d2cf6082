#!/usr/bin/env bash
# The whole test suite: what CI runs and what a developer runs before pushing.
#   scripts/check.sh          format check, clippy, rustdoc, Rust tests, then the Python
#                             package built into a fresh virtualenv and its pytest suite
# SLAG_WHEEL_PROFILE=release builds the wheel as a user's `pip install .` does
# (default here: dev, which reuses the Rust test build's artefacts).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

echo "== cargo doc (broken intra-doc links and other rustdoc warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace --quiet

echo "== cargo test"
cargo test --workspace

echo "== Python: pip install .[test] into a fresh virtualenv, then pytest"
venv="target/check-venv"
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
MATURIN_PEP517_ARGS="--profile ${SLAG_WHEEL_PROFILE:-dev}" \
    "$venv/bin/python" -m pip install --quiet ".[test]"
# The CLI-agreement test runs the `slag` binary that `cargo test --workspace`
# has just built. Left to itself it would run `cargo build -p slag-cli`, whose
# features are resolved for that one package (no numpy/pyo3 in the graph) and
# so differ from the workspace's: on a clean checkout that rebuilds nalgebra,
# rapier, Clarabel and our crates, about four minutes of CI.
SLAG_CLI="$PWD/target/debug/slag" \
    "$venv/bin/python" -m pytest -q -p no:cacheprovider tests
