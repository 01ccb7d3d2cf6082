"""Run one hard box trial (the occluder pressed against the target) and
plot it: the paddle path with each plan's nominal path, the MAP
localisation error and Θ per filter update.

    pip install '.[plot]'
    python examples/hard_trial.py --seed 0 --out hard_trial.png
"""

from __future__ import annotations

import argparse

import slag


def goal_threshold(config: slag.Config) -> float:
    """The goal threshold ω of ``config`` (``planner.controller.goal_probability``)."""
    return float(config.to_dict()["planner"]["controller"]["goal_probability"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="the trial's seed")
    parser.add_argument("--config", help="a TOML configuration (see `slag config`)")
    parser.add_argument("--out", default="hard_trial.png", help="where to write the figure")
    args = parser.parse_args()

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # matplotlib is an optional dependency
        raise SystemExit("this example plots with matplotlib: pip install '.[plot]'") from e

    config = slag.Config.load(args.config) if args.config else slag.Config()
    result = slag.run_trial(config, args.seed, contingency="hard")
    s = result.summary
    print(result)

    fig, (ax_path, ax_err, ax_theta) = plt.subplots(1, 3, figsize=(15, 4.5))
    tip = result.tip
    ax_path.plot(tip[:, 0], tip[:, 1], "k-", lw=2, label="paddle tip")
    for p in result.plans:
        path = p["nominal_tip_path"]
        ax_path.plot(path[:, 0], path[:, 1], "--", lw=1, label=f"plan {p['index']} (nominal)")
    ax_path.set_xlabel("x (m)")
    ax_path.set_ylabel("y (m)")
    ax_path.set_aspect("equal")
    ax_path.legend(fontsize=7)
    ax_path.set_title(f"hard, seed {s['seed']}: {s['pushes']} pushes, final error {100 * s['final_error_m']:.1f} cm")

    ax_err.plot(result.update, 100 * result.map_error_m)
    ax_err.set_xlabel("filter update")
    ax_err.set_ylabel("MAP corner error (cm)")
    for p in result.plans:
        ax_err.axvline(p["after_update"], color="grey", lw=0.5)

    # The controller stops once Θ ≥ ω: draw the configuration's ω.
    omega = goal_threshold(config)
    ax_theta.plot(result.update, result.goal_probability, label="Θ")
    ax_theta.axhline(omega, color="r", lw=0.5, label=f"ω = {omega:g} (goal threshold)")
    ax_theta.set_xlabel("filter update")
    ax_theta.set_ylabel("Θ (goal probability)")
    ax_theta.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
