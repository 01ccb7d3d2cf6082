"""The step-edge domain written in Python: the same model as slag-core's
``domains::step_edge`` (the Rust one is ``slag.StepEdgeModel()``).

A range sensor at ``q`` (known, ``q' = q + u``, ``|u| <= 0.05``) must come to
rest over a box edge at ``e`` (uncertain, static); it reads
``h = 0.6 - 0.3 σ((q - e) / 0.01)`` with noise ``N(0, 0.01²)``. The prior
over ``e`` is an equal mixture of ``N(±0.1, 0.03²)``; the sensor starts at
``-0.3``; the goal is ``q = e``.

Run it: ``python examples/step_edge.py`` checks the model's derivatives,
plans and runs one trial with the Python model and prints what the
controller did.
"""

from __future__ import annotations

import math

import numpy as np

BASELINE = 0.6
STEP_HEIGHT = 0.3
STEP_WIDTH = 0.01
NOISE_STD = 0.01
MAX_SPEED = 0.05
START = -0.3
PRIOR_MODES = (-0.1, 0.1)
PRIOR_STD = 0.03
GRID_RANGE = (-0.25, 0.25)
GRID_BINS = 200


def _sigmoid(x) -> tuple[float, float, float]:
    """σ, σ' and σ'' at s = (q - e) / w."""
    s = (x[0] - x[1]) / STEP_WIDTH
    sig = 1.0 / (1.0 + math.exp(-s))
    d1 = sig * (1.0 - sig)
    return sig, d1, d1 * (1.0 - 2.0 * sig)


class StepEdge:
    """Dynamics, observation and goal of the step-edge domain, with
    analytic derivatives (leave those methods out to get finite
    differences)."""

    known_dim = 1
    uncertain_dim = 1
    action_dim = 1
    observation_dim = 1
    goal_dim = 1
    action_bounds = ([-MAX_SPEED], [MAX_SPEED])
    noise_covariance = np.array([[NOISE_STD**2]])

    def step(self, x, u):
        return np.array([x[0] + u[0], x[1]])

    def dynamics_jacobians(self, x, u):
        return np.eye(2), np.array([[1.0], [0.0]])

    def observe(self, x):
        return np.array([BASELINE - STEP_HEIGHT * _sigmoid(x)[0]])

    def observation_jacobian(self, x):
        dq = -STEP_HEIGHT * _sigmoid(x)[1] / STEP_WIDTH
        return np.array([[dq, -dq]])

    def observation_jacobian_derivatives(self, x):
        hqq = -STEP_HEIGHT * _sigmoid(x)[2] / (STEP_WIDTH * STEP_WIDTH)
        return np.array([[[hqq, -hqq]], [[-hqq, hqq]]])

    def goal(self, x):
        return np.array([x[0] - x[1]])

    def goal_jacobian(self, x):
        return np.array([[1.0, -1.0]])


class StepEdgeFiniteDifferences(StepEdge):
    """The same model with every derivative left to finite differences."""

    dynamics_jacobians = None  # type: ignore[assignment]
    observation_jacobian = None  # type: ignore[assignment]
    observation_jacobian_derivatives = None  # type: ignore[assignment]
    goal_jacobian = None  # type: ignore[assignment]


def prior_log_density(e: float) -> float:
    """Log prior density of the edge (up to a constant), as slag-core's."""
    a = [-0.5 * ((e - m) / PRIOR_STD) ** 2 for m in PRIOR_MODES]
    top = max(a)
    return top + math.log(math.exp(a[0] - top) + math.exp(a[1] - top))


def histogram_prior():
    """The prior as a 200-bin histogram over e in [-0.25, 0.25]."""
    import slag

    return slag.HistogramBelief(
        [GRID_RANGE[0]],
        [GRID_RANGE[1]],
        [GRID_BINS],
        log_density=lambda centres: [prior_log_density(c[0]) for c in centres],
    )


class StepEdgeWorld:
    """The simulated world: a true edge and noisy range readings."""

    def __init__(self, edge: float, seed: int = 0, start: float = START):
        self.q = start
        self.edge = edge
        self.rng = np.random.default_rng(seed)

    def known_state(self):
        return np.array([self.q])

    def execute(self, u):
        self.q += float(np.clip(u[0], -MAX_SPEED, MAX_SPEED))
        s = (self.q - self.edge) / STEP_WIDTH
        z = BASELINE - STEP_HEIGHT / (1.0 + math.exp(-s)) + NOISE_STD * self.rng.standard_normal()
        return np.array([self.q]), np.array([z])


def main() -> None:
    import slag

    # The derivatives written above, against finite differences, before
    # planning with them (on the sigmoid's flank, where they are largest).
    for check in slag.check_derivatives(StepEdge(), [0.02, 0.005], [0.01]):
        assert check["passed"], check
    world = StepEdgeWorld(edge=0.08, seed=1)
    run = slag.run_controller(StepEdge(), histogram_prior(), world, seed=2)
    print(
        f"{run['termination']} after {run['updates']} updates and {len(run['plans'])} plans: "
        f"sensor at {world.q:+.4f}, edge at {world.edge:+.4f}, Θ = {run['goal_probability']:.2f}"
    )


if __name__ == "__main__":
    main()
