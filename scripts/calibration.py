#!/usr/bin/env python3
"""How well calibrated the box filter's belief over the target's corner is
before anything touches the boxes.

Success rates of 12 hard trials are chaotic (a small change moves which
seeds fail); the belief over `s` before contact is not. For each trial this
runs `slag trial --json` and scores every filter update made while neither
box has moved more than 2 mm from its start:

* the log probability of the `s` bin that holds the true corner (a proper
  scoring rule: higher is better; a belief spread evenly over the ~11 bins
  that a pressed pair's unknown widths allow scores about -2.4), and
* the fraction of those updates with less than 5 % within one bin of the
  truth (confidently wrong).

    scripts/calibration.py --contingency hard --seeds 24 [--config FILE]

Builds the release binary first (`cargo build --release -p slag-cli`).
"""

import argparse
import json
import math
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BINARY = ROOT / "target" / "release" / "slag"
MOVED_M = 0.002


def along(line, point):
    """The coordinate of `point` along the fitted front line."""
    (ox, oy), a = line["origin"], line["angle_rad"]
    return math.cos(a) * (point[0] - ox) + math.sin(a) * (point[1] - oy)


def score(trace_file, s_axis):
    """(log P(true bin) per update, count of confidently wrong updates)."""
    d = json.loads(Path(trace_file).read_text())
    lo, hi, bins = s_axis
    width = (hi - lo) / bins
    first = d["trace"][0]
    c0, o0 = first["true_target"]["corner"], first["true_occluder"]["corner"]
    truth = along(d["line"], c0)
    b = min(bins - 1, max(0, int(math.floor((truth - lo) / width))))
    logs, wrong = [], 0
    for r in d["trace"]:
        c, o = r["true_target"]["corner"], r["true_occluder"]["corner"]
        if math.dist(c, c0) > MOVED_M or math.dist(o, o0) > MOVED_M:
            break
        m = r["marginals"][0]
        logs.append(math.log(max(m[b], 1e-12)))
        if sum(m[max(0, b - 1) : b + 2]) < 0.05:
            wrong += 1
    return logs, wrong


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--contingency", default="hard", choices=["easy", "hard"])
    p.add_argument("--seeds", type=int, default=24)
    p.add_argument("--config", help="a TOML patch for `slag trial --config`")
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args()

    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "slag-cli"], cwd=ROOT, check=True
    )
    config = ["--config", args.config] if args.config else []
    shown = subprocess.run(
        [str(BINARY), "config"], capture_output=True, text=True, check=True
    ).stdout
    axis = tomllib.loads(shown)["scenario"]["filter"]["grid"]["s_m"]
    if args.config:
        patch = tomllib.loads(Path(args.config).read_text())
        axis |= patch.get("scenario", {}).get("filter", {}).get("grid", {}).get("s_m", {})
    s_axis = (axis["min"], axis["max"], axis["bins"])

    with tempfile.TemporaryDirectory() as out:

        def run(seed):
            f = Path(out) / f"{seed}.json"
            cmd = [str(BINARY), "trial", "--contingency", args.contingency]
            cmd += ["--seed", str(seed), *config, "--json", str(f)]
            subprocess.run(cmd, capture_output=True, check=True)
            return seed, score(f, s_axis)

        with ThreadPoolExecutor(args.jobs) as pool:
            results = sorted(pool.map(run, range(args.seeds)))

    logs = [v for _, (l, _) in results for v in l]
    wrong = sum(w for _, (_, w) in results)
    if not logs:
        sys.exit("no update before contact")
    print(
        f"{args.contingency} seeds 0–{args.seeds - 1}: {len(logs)} updates before any box "
        f"moved; mean log P(true s bin) = {sum(logs) / len(logs):.2f}; "
        f"confidently wrong (P(true bin ± 1) < 0.05): {wrong / len(logs):.1%}"
    )
    for seed, (l, w) in results:
        mean = sum(l) / len(l) if l else float("nan")
        print(f"  seed {seed:2}: {len(l):3} updates, mean log P {mean:7.2f}, wrong {w}")


if __name__ == "__main__":
    main()
