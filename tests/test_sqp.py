"""The SQP solver on its own, from Python: Hock–Schittkowski problems to
their published optima, and the ways a user's program can be wrong."""

import math

import numpy as np
import pytest

import slag

# HS71: min x1 x4 (x1 + x2 + x3) + x3  s.t.  x1 x2 x3 x4 >= 25,  sum x^2 = 40,
# 1 <= x <= 5; from (1, 5, 5, 1). Optimum (Hock & Schittkowski 1981):
HS71_X = np.array([1.0, 4.7429994, 3.8211503, 1.3794082])
HS71_F = 17.0140173


def hs71_objective(x):
    return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]


def hs71_gradient(x):
    return np.array(
        [x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1.0, x[0] * (x[0] + x[1] + x[2])]
    )


HS71_EQ = (lambda x: np.array([x @ x - 40.0]), lambda x: 2.0 * x[None, :])
HS71_INEQ = (lambda x: np.array([25.0 - np.prod(x)]), lambda x: -np.prod(x) / x[None, :])


def solve_hs71(**kwargs):
    args = dict(
        gradient=hs71_gradient,
        equalities=HS71_EQ,
        inequalities=HS71_INEQ,
        bounds=(np.ones(4), 5 * np.ones(4)),
    )
    args.update(kwargs)
    return slag.minimize(hs71_objective, [1.0, 5.0, 5.0, 1.0], **args)


def test_hs71_reaches_the_published_optimum():
    r = solve_hs71()
    assert r.converged and r.status == "converged"
    np.testing.assert_allclose(r.x, HS71_X, rtol=1e-6)
    assert abs(r.objective - HS71_F) < 1e-6
    assert r.constraint_violation <= 1e-8
    assert r.inequality_multipliers[0] > 0, "the product constraint is active"
    assert np.all((r.x >= 1.0) & (r.x <= 5.0))


def test_hs71_with_sparse_triplet_jacobians_and_finite_difference_gradient():
    def eq_jac(x):
        return (np.zeros(4), np.arange(4), 2.0 * x)

    r = solve_hs71(gradient=None, equalities=(HS71_EQ[0], eq_jac))
    assert r.converged
    np.testing.assert_allclose(r.x, HS71_X, rtol=1e-5)


def test_hs6_with_exact_hessian_and_settings():
    # HS6: min (1 - x1)^2 s.t. 10 (x2 - x1^2) = 0; optimum (1, 1), f = 0.
    r = slag.minimize(
        lambda x: (1 - x[0]) ** 2,
        [-1.2, 1.0],
        gradient=lambda x: np.array([-2 * (1 - x[0]), 0.0]),
        equalities=(lambda x: [10 * (x[1] - x[0] ** 2)], lambda x: [[-20 * x[0], 10.0]]),
        settings={"max_iterations": 500},
    )
    assert r.converged
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-6)


def test_iteration_limit_is_a_status_not_an_error():
    r = solve_hs71(settings={"max_iterations": 1})
    assert r.status == "iteration_limit" and not r.converged


def test_callback_exception_propagates_as_itself():
    class Mine(Exception):
        pass

    def objective(x):
        raise Mine("from the objective")

    with pytest.raises(Mine, match="from the objective"):
        slag.minimize(objective, [1.0])

    def jac(x):
        raise ZeroDivisionError("in the Jacobian")

    with pytest.raises(ZeroDivisionError):
        solve_hs71(equalities=(HS71_EQ[0], jac))


def test_nan_from_a_callback_is_a_typed_error():
    with pytest.raises(slag.NonFiniteError):
        slag.minimize(lambda x: float("nan"), [1.0, 2.0])
    with pytest.raises(slag.NonFiniteError):
        solve_hs71(gradient=lambda x: np.full(4, np.nan))
    assert issubclass(slag.NonFiniteError, slag.SlagError)


def test_wrong_shapes_and_dtypes_raise():
    with pytest.raises(slag.DimensionError, match="gradient"):
        solve_hs71(gradient=lambda x: np.zeros(3))
    with pytest.raises(slag.DimensionError, match="equality_jacobian"):
        solve_hs71(equalities=(HS71_EQ[0], lambda x: np.zeros((2, 4))))
    with pytest.raises(slag.DimensionError, match="bounds"):
        solve_hs71(bounds=(np.ones(3), 5 * np.ones(3)))
    with pytest.raises(slag.DimensionError, match="x0"):
        slag.minimize(hs71_objective, np.ones((2, 2)))
    with pytest.raises(TypeError, match="x0"):
        slag.minimize(hs71_objective, np.array([1, 2, 3, 4], dtype=complex))
    with pytest.raises(TypeError):
        slag.minimize(hs71_objective, ["a", "b"])


def test_bad_settings_raise_config_error():
    with pytest.raises(slag.ConfigError, match="max_iteration"):
        solve_hs71(settings={"max_iteration": 3})
    with pytest.raises(slag.ConfigError, match="initial_trust_radius"):
        solve_hs71(settings={"initial_trust_radius": -1.0})
    with pytest.raises(slag.ConfigError):
        solve_hs71(bounds=(5 * np.ones(4), np.ones(4)))


def test_the_multipliers_follow_the_documented_sign_convention():
    """min x0 + x1 on the circle x0² + x1² = 2, then also with x0 >= 0.5
    (written 0.5 - x0 <= 0, active at the optimum): the multipliers are the
    analytic KKT ones of the stubs' convention ∇f + Jᵀλ + Gᵀν = 0, ν ≥ 0."""
    f = lambda x: float(x[0] + x[1])
    grad = lambda x: np.array([1.0, 1.0])
    c = lambda x: np.array([x[0] ** 2 + x[1] ** 2 - 2.0])
    jc = lambda x: np.array([[2 * x[0], 2 * x[1]]])
    # Equality alone: at (-1, -1), 1 + λ·(-2) = 0, so λ = 0.5.
    r = slag.minimize(f, [-0.5, -1.5], gradient=grad, equalities=(c, jc))
    assert r.converged
    np.testing.assert_allclose(r.x, [-1.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(r.equality_multipliers, [0.5], atol=1e-6)
    # With 0.5 - x0 <= 0 active: optimum (0.5, -√1.75); stationarity
    # 1 + 2·0.5·λ - ν = 0 and 1 + 2·x1·λ = 0.
    g = lambda x: np.array([0.5 - x[0]])
    jg = lambda x: np.array([[-1.0, 0.0]])
    r = slag.minimize(f, [1.0, -1.0], gradient=grad, equalities=(c, jc), inequalities=(g, jg))
    assert r.converged
    x1 = -np.sqrt(1.75)
    np.testing.assert_allclose(r.x, [0.5, x1], atol=1e-6)
    lam = -1.0 / (2 * x1)
    np.testing.assert_allclose(r.equality_multipliers, [lam], atol=1e-6)
    np.testing.assert_allclose(r.inequality_multipliers, [1.0 + lam], atol=1e-6)
    assert r.inequality_multipliers[0] > 0


def test_trial_points_where_the_objective_is_nan_are_counted():
    # (x - 2)², undefined beyond 1.5: every step past it is rejected.
    def f(x):
        return math.nan if x[0] > 1.5 else (x[0] - 2.0) ** 2

    r = slag.minimize(f, [0.0], gradient=lambda x: [2.0 * (x[0] - 2.0)])
    assert r.unevaluated_trials > 0
    assert r.x[0] <= 1.5
    assert slag.minimize(lambda x: (x[0] - 1.0) ** 2, [0.0]).unevaluated_trials == 0


def test_a_callback_sees_each_iteration_and_can_stop_the_solve():
    seen = []
    watched = solve_hs71(callback=lambda stats: seen.append(stats))
    plain = solve_hs71()
    np.testing.assert_array_equal(watched.x, plain.x)
    assert watched.iterations == plain.iterations == len(seen)
    assert [s["iteration"] for s in seen] == list(range(1, len(seen) + 1))
    # The first iteration starts at x0, inside the bounds already.
    assert seen[0]["objective"] == hs71_objective(np.array([1.0, 5.0, 5.0, 1.0]))
    assert seen[-1]["accepted"] in (True, False) and seen[-1]["trust_radius"] > 0
    # A truthy return after the third iteration: its point, as a solve
    # limited to three iterations leaves it.
    stopped = solve_hs71(callback=lambda stats: stats["iteration"] == 3)
    assert stopped.status == "interrupted" and not stopped.converged
    assert stopped.iterations == 3
    limited = solve_hs71(settings={"max_iterations": 3})
    assert limited.status == "iteration_limit"
    np.testing.assert_array_equal(stopped.x, limited.x)


def test_a_callback_exception_stops_the_solve_and_is_raised():
    def broken(stats):
        raise ValueError(f"callback broke at iteration {stats['iteration']}")

    with pytest.raises(ValueError, match="callback broke at iteration 1"):
        solve_hs71(callback=broken)
    with pytest.raises(TypeError, match="callback: need a callable, got int"):
        solve_hs71(callback=3)
