#!/usr/bin/env bash
# The filter's speed against a baseline revision, measured side by side.
#   scripts/speed_ratio.sh BASE [ROUNDS] [CALLS]
# builds the `filter_timing` example (crates/slag-sim/examples) in release at
# BASE (in a git worktree with its own target directory) and in this checkout,
# checks that both print the same checksums (the same numbers computed), then
# runs the two alternately ROUNDS times (default 30) of CALLS calls each
# (default 100) and prints each build's medians and the median of the paired
# ratios (this checkout / BASE). On a shared machine whose speed drifts, the
# paired ratio is the number to quote; many short rounds beat a few long ones
# (2026-12-24: 8 and 10 rounds of 200 calls put two changes at 0.92 and 0.97,
# where 30 rounds of 100 put them at 0.97 together).
# A BASE from before the example was added gets this checkout's copy of it
# (it builds on revisions whose public API it uses, 2026-12-20 and later).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: scripts/speed_ratio.sh BASE [ROUNDS] [CALLS]}
rounds=${2:-30}
calls=${3:-100}
work=$(mktemp -d)
trap 'git worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

git worktree add --detach "$work/base" "$base" >/dev/null
example=crates/slag-sim/examples/filter_timing.rs
if [ ! -f "$work/base/$example" ]; then
    mkdir -p "$work/base/$(dirname "$example")"
    cp "$example" "$work/base/$example"
fi
(cd "$work/base" && cargo build --release --quiet -p slag-sim --example filter_timing)
cargo build --release --quiet -p slag-sim --example filter_timing
cp "$work/base/target/release/examples/filter_timing" "$work/base.bin"
cp target/release/examples/filter_timing "$work/head.bin"

checksums() { "$1" 3 | grep -o 'checksum [^)]*'; }
if [ "$(checksums "$work/base.bin")" != "$(checksums "$work/head.bin")" ]; then
    echo "note: the two builds compute different log-likelihoods (checksums differ)"
fi

for _ in $(seq "$rounds"); do
    "$work/base.bin" "$calls" | awk '/^sum/ {print $2}' >> "$work/base.txt"
    "$work/head.bin" "$calls" | awk '/^sum/ {print $2}' >> "$work/head.txt"
done
python3 - "$work/base.txt" "$work/head.txt" "$base" <<'PY'
import statistics, sys
base = [float(x) for x in open(sys.argv[1])]
head = [float(x) for x in open(sys.argv[2])]
ratios = [h / b for b, h in zip(base, head)]
print(f"log_likelihood_batch, paper's grid, easy + hard scene (ms per pair of calls, {len(base)} rounds)")
print(f"  {sys.argv[3]}: median {statistics.median(base):.3f}, runs {sorted(base)}")
print(f"  this checkout: median {statistics.median(head):.3f}, runs {sorted(head)}")
print(f"  paired ratio (this checkout / base): median {statistics.median(ratios):.3f}, "
      f"range {min(ratios):.3f}-{max(ratios):.3f}")
PY
