#!/usr/bin/env bash
# The whole test suite: what CI runs and what a developer runs before pushing.
#   scripts/check.sh          format check, clippy, Rust tests (and Python tests once built)
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

echo "== cargo test"
cargo test --workspace
