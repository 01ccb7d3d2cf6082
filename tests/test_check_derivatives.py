"""``slag.check_derivatives``: a model's own derivatives against finite
differences. Truth: the step-edge model's derivatives (analytic, in Rust and
in ``examples/step_edge.py``) and a model whose one wrong entry is known."""

import math

import numpy as np
import pytest

import slag
from step_edge import StepEdge, StepEdgeFiniteDifferences

NAMES = [
    "dynamics_jacobians A",
    "dynamics_jacobians B",
    "observation_jacobian",
    "observation_jacobian_derivatives",
    "goal_jacobian",
]


class Swing:
    """A two-state model with analytic derivatives; ``slip`` flips the sign
    of ``∂h₁/∂x₀`` (entry ``(1, 0)`` of ``H``)."""

    known_dim = 1
    uncertain_dim = 1
    action_dim = 1
    observation_dim = 2
    goal_dim = 1
    noise_covariance = np.eye(2)

    def __init__(self, slip=False):
        self.sign = -1.0 if slip else 1.0

    def step(self, x, u):
        return np.array([x[0] + 0.1 * math.sin(x[1]) * u[0], x[1]])

    def dynamics_jacobians(self, x, u):
        a = np.array([[1.0, 0.1 * math.cos(x[1]) * u[0]], [0.0, 1.0]])
        return a, np.array([[0.1 * math.sin(x[1])], [0.0]])

    def observe(self, x):
        return np.array([x[0] * x[1], math.exp(x[0] - x[1])])

    def observation_jacobian(self, x):
        e = math.exp(x[0] - x[1])
        return np.array([[x[1], x[0]], [self.sign * e, -e]])

    def goal(self, x):
        return np.array([x[0] ** 3])

    def goal_jacobian(self, x):
        return np.array([[3.0 * x[0] ** 2, 0.0]])


@pytest.mark.parametrize("model", [slag.StepEdgeModel(), StepEdge()])
@pytest.mark.parametrize("x", [[0.02, 0.005], [0.0, 0.0], [-0.3, 0.1]])
def test_the_step_edge_derivatives_pass(model, x):
    checks = slag.check_derivatives(model, x, [0.01])
    assert [c["name"] for c in checks] == NAMES
    for c in checks:
        assert c["passed"], c
        assert c["max_error"] < 1e-8, c


def test_a_wrong_entry_is_named_with_both_values():
    x = [0.7, -1.3]
    e = math.exp(2.0)
    good = slag.check_derivatives(Swing(), x, [0.4])
    assert [c["name"] for c in good] == [
        "dynamics_jacobians A",
        "dynamics_jacobians B",
        "observation_jacobian",
        "goal_jacobian",
    ]
    assert all(c["passed"] and c["max_error"] < 1e-9 for c in good), good
    bad = {c["name"]: c for c in slag.check_derivatives(Swing(slip=True), x, [0.4])}
    h = bad["observation_jacobian"]
    assert not h["passed"]
    assert h["entry"] == (1, 0)
    assert h["analytic"] == pytest.approx(-e, rel=1e-12)
    assert h["finite_difference"] == pytest.approx(e, rel=1e-9)
    assert h["max_error"] == pytest.approx(2 * e / (1 + e), rel=1e-8)
    for name in ["dynamics_jacobians A", "dynamics_jacobians B", "goal_jacobian"]:
        assert bad[name]["passed"], bad[name]


def test_the_tolerance_decides_passed():
    checks = slag.check_derivatives(Swing(slip=True), [0.7, -1.3], [0.4], tolerance=10.0)
    assert all(c["passed"] for c in checks)


def test_a_model_without_derivatives_has_nothing_to_check():
    assert slag.check_derivatives(StepEdgeFiniteDifferences(), [0.0, 0.0], [0.0]) == []


def test_bad_input_is_a_typed_error():
    with pytest.raises(slag.DimensionError, match="x"):
        slag.check_derivatives(Swing(), [0.0, 0.0, 0.0], [0.0])
    with pytest.raises(slag.DimensionError, match="u"):
        slag.check_derivatives(Swing(), [0.0, 0.0], [0.0, 1.0])
    with pytest.raises(slag.NonFiniteError, match="state x"):
        slag.check_derivatives(Swing(), [0.0, float("nan")], [0.0])
    for tolerance in [-1.0, float("nan"), float("inf")]:
        with pytest.raises(slag.ConfigError, match="tolerance"):
            slag.check_derivatives(Swing(), [0.0, 0.0], [0.0], tolerance=tolerance)

    class WrongShape(Swing):
        def goal_jacobian(self, x):
            return np.array([3.0 * x[0] ** 2, 0.0])  # (2,), not (1, 2)

    with pytest.raises(slag.DimensionError, match="goal_jacobian"):
        slag.check_derivatives(WrongShape(), [0.5, 0.5], [0.0])

    class Raises(Swing):
        def observation_jacobian(self, x):
            raise KeyError("from the model")

    with pytest.raises(KeyError, match="from the model"):
        slag.check_derivatives(Raises(), [0.5, 0.5], [0.0])
