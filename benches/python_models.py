"""The cost of a model written in Python: one step-edge `CreatePlan`
(k = 15, T = 20, histogram prior, from the start) with slag-core's Rust
model against the same model in Python (analytic derivatives, and finite
differences). Prints medians and the ratios.

    python benches/python_models.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "examples"))

import slag  # noqa: E402
from step_edge import START, StepEdge, StepEdgeFiniteDifferences, histogram_prior  # noqa: E402


def median_seconds(model, belief, repeats: int) -> tuple[float, dict]:
    times = []
    plan = {}
    for i in range(repeats):
        start = time.perf_counter()
        plan = slag.create_plan(model, belief, [START], seed=i % 5)
        times.append(time.perf_counter() - start)
    return statistics.median(times), plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    belief = histogram_prior()
    rust, _ = median_seconds(slag.StepEdgeModel(), belief, args.repeats)
    print(f"Rust model:                     median {1e3 * rust:8.1f} ms per plan")
    for name, model in [("Python model (analytic)", StepEdge()), ("Python model (finite diff.)", StepEdgeFiniteDifferences())]:
        t, _ = median_seconds(model, belief, args.repeats)
        print(f"{name + ':':31s} median {1e3 * t:8.1f} ms per plan, {t / rust:5.1f}x the Rust model")


if __name__ == "__main__":
    main()
