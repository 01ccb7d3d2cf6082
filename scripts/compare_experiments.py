#!/usr/bin/env python3
"""Compares two `slag experiment` output directories seed by seed.

A trial's outcome is chaotic in the belief (a small change of the filter
flips a third of the hard trials, both ways), so two settings are compared
on the seeds both ran: successes of each, the trials one won and the other
lost, the exact two-sided sign test on those, failures of 10 cm or more and
the median number of filter updates.

    scripts/compare_experiments.py BASE_DIR OTHER_DIR [--contingency hard]

Prints which directory is which, then one line per contingency both
directories hold (OTHER's numbers first); exits with 2 if they share no seed
of any.
"""

import argparse
import json
import math
import statistics
import sys
from pathlib import Path


def trials(directory: Path) -> dict[str, dict[int, dict]]:
    """The finished trials of `directory`'s summary.json by contingency and seed."""
    summary = json.loads((directory / "summary.json").read_text())
    return {
        name: {t["seed"]: t for t in c["trials"]}
        for name, c in summary["contingencies"].items()
    }


def sign_test(won: int, lost: int) -> float:
    """Two-sided exact binomial test of `won` against `lost` at p = 1/2."""
    n = won + lost
    if n == 0:
        return 1.0
    k = min(won, lost)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def compare(base: dict[int, dict], other: dict[int, dict]) -> dict | None:
    """The comparison on the seeds both hold (None if none)."""
    seeds = sorted(set(base) & set(other))
    if not seeds:
        return None
    ok = lambda d, s: bool(d[s]["success"])  # noqa: E731
    won = [s for s in seeds if ok(other, s) and not ok(base, s)]
    lost = [s for s in seeds if ok(base, s) and not ok(other, s)]
    far = lambda d: sum(d[s]["final_error_m"] >= 0.10 for s in seeds)  # noqa: E731
    median = lambda d: statistics.median(d[s]["filter_updates"] for s in seeds)  # noqa: E731
    return {
        "seeds": (seeds[0], seeds[-1], len(seeds)),
        "successes": (sum(ok(base, s) for s in seeds), sum(ok(other, s) for s in seeds)),
        "won": won,
        "lost": lost,
        "sign_test_p": sign_test(len(won), len(lost)),
        "failures_10cm": (far(base), far(other)),
        "median_updates": (median(base), median(other)),
    }


def line(name: str, c: dict) -> str:
    first, last, n = c["seeds"]
    (sa, sb), (fa, fb), (ma, mb) = c["successes"], c["failures_10cm"], c["median_updates"]
    return (
        f"{name} seeds {first}-{last} ({n}): {sb} / {n} against {sa} / {n}; "
        f"won {len(c['won'])}, lost {len(c['lost'])} (sign test p = {c['sign_test_p']:.3f}); "
        f"failures >= 10 cm {fb} against {fa}; median updates {mb} against {ma}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("base", type=Path, help="the reference experiment directory")
    parser.add_argument("other", type=Path, help="the experiment directory compared with it")
    parser.add_argument("--contingency", help="only this contingency (easy or hard)")
    args = parser.parse_args()
    try:
        base, other = trials(args.base), trials(args.other)
    except (OSError, json.JSONDecodeError, KeyError) as e:
        print(f"compare_experiments: cannot read a summary.json: {e}", file=sys.stderr)
        return 2
    names = [n for n in base if n in other and args.contingency in (None, n)]
    print(f"{args.other} (first) against {args.base} (second); won and lost are {args.other}'s:")
    printed = 0
    for name in names:
        c = compare(base[name], other[name])
        if c is not None:
            print(line(name, c))
            printed += 1
    if printed == 0:
        print("compare_experiments: the two directories share no seed", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
