"""The generic API: the step-edge domain written in Python (examples/)
gives the same plans and the same controller run as slag-core's Rust one."""

import pickle

import numpy as np
import pytest

import slag
from step_edge import (
    BASELINE,
    GRID_BINS,
    NOISE_STD,
    START,
    STEP_HEIGHT,
    STEP_WIDTH,
    StepEdge,
    StepEdgeFiniteDifferences,
    StepEdgeWorld,
    histogram_prior,
    prior_log_density,
)

RUST = slag.StepEdgeModel()


@pytest.fixture(scope="module")
def prior():
    return histogram_prior()


def test_histogram_prior_is_the_bimodal_mixture(prior):
    p = prior.probabilities
    assert p.shape == (GRID_BINS,) and abs(p.sum() - 1.0) < 1e-12
    centres = prior.centres[:, 0]
    # Closed form: the normalised mixture density at the cell centres.
    dens = np.exp([prior_log_density(e) for e in centres])
    np.testing.assert_allclose(p, dens / dens.sum(), rtol=1e-12)
    assert abs(prior.mean()[0]) < 1e-9, "symmetric about 0"
    again = pickle.loads(pickle.dumps(prior))
    np.testing.assert_allclose(again.probabilities, p, rtol=1e-13)


@pytest.mark.parametrize("seed", [0, 3])
def test_python_model_plans_as_the_rust_one(prior, seed):
    rust = slag.create_plan(RUST, prior, [START], seed=seed)
    py = slag.create_plan(StepEdge(), prior, [START], seed=seed)
    assert rust["converged"] and py["converged"]
    np.testing.assert_array_equal(py["samples"], rust["samples"])
    np.testing.assert_allclose(py["actions"], rust["actions"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(py["states"], rust["states"], rtol=0, atol=1e-12)
    assert py["cost"] == pytest.approx(rust["cost"], abs=1e-12)
    assert py["iterations"] == rust["iterations"]


def test_finite_difference_defaults_give_nearly_the_same_plan(prior):
    rust = slag.create_plan(RUST, prior, [START], seed=3)
    fd = slag.create_plan(StepEdgeFiniteDifferences(), prior, [START], seed=3)
    np.testing.assert_allclose(fd["actions"], rust["actions"], atol=1e-6)
    assert fd["cost"] == pytest.approx(rust["cost"], rel=1e-6)


def test_dirtran_from_samples_matches_and_meets_the_goal():
    samples = np.array([[START, 0.1], [START, -0.1], [START, 0.05]])
    rust = slag.solve_dirtran(RUST, samples, horizon=20)
    py = slag.solve_dirtran(StepEdge(), samples, horizon=20)
    assert rust["converged"] and py["converged"]
    np.testing.assert_allclose(py["actions"], rust["actions"], atol=1e-12)
    assert py["actions"].shape == (19, 1) and py["states"].shape == (3, 20, 2)
    # The goal constraint: the hypothesis ends over its edge.
    assert abs(py["states"][0, -1, 0] - 0.1) < 1e-6
    assert np.all(np.abs(py["actions"]) <= 0.05 + 1e-12)


def test_direct_transcription_is_available():
    samples = np.array([[START, 0.1], [START, -0.1]])
    r = slag.solve_dirtran(StepEdge(), samples, horizon=5, transcription="direct", sqp={"max_iterations": 5})
    assert r["actions"].shape == (4, 1)


def test_controller_run_with_python_model_matches_rust(prior):
    edge = 0.093
    runs = [
        slag.run_controller(model, prior, StepEdgeWorld(edge, seed=5), seed=7)
        for model in (RUST, StepEdge())
    ]
    rust, py = runs
    assert rust["termination"] == "goal_reached"
    assert py["termination"] == rust["termination"]
    assert py["updates"] == rust["updates"] and len(py["plans"]) == len(rust["plans"])
    np.testing.assert_allclose(py["known"], rust["known"], atol=1e-12)
    np.testing.assert_allclose(
        py["belief"].probabilities, rust["belief"].probabilities, atol=1e-12
    )
    # It did its job: the sensor rests over the true edge.
    assert abs(py["known"][-1, 0] - edge) < 0.02
    assert py["theta"][-1] >= 0.5
    assert py["z"].shape == (py["updates"], 1) and py["mode"].shape == (py["updates"], 1)


def test_on_update_can_stop_the_run_and_a_second_run_continues(prior):
    edge = 0.093
    seen = []

    def stop_after_three(update):
        seen.append(update)
        return update["update"] == 2

    world = StepEdgeWorld(edge, seed=5)
    first = slag.run_controller(RUST, prior, world, seed=7, on_update=stop_after_three)
    assert first["termination"] == "stopped"
    # One measurement per action: the run stops on the third.
    assert first["updates"] == 3 and len(seen) == 3
    assert [u["update"] for u in seen] == [0, 1, 2]
    np.testing.assert_allclose(seen[-1]["known"], first["known"][-1])
    assert seen[-1]["theta"] == first["theta"][-1]
    assert first["plans"][-1]["end"] == "stopped"
    # The returned belief is the filter's after those three scans: Bayes'
    # rule by hand on the grid, with the model's Gaussian likelihood.
    e = prior.centres[:, 0]
    log_post = prior.log_probabilities.copy()
    for q, z in zip(first["known"][:, 0], first["z"][:, 0]):
        h = BASELINE - STEP_HEIGHT / (1.0 + np.exp(-(q - e) / STEP_WIDTH))
        log_post += -0.5 * ((z - h) / NOISE_STD) ** 2
    post = np.exp(log_post - log_post.max())
    np.testing.assert_allclose(first["belief"].probabilities, post / post.sum(), atol=1e-12)
    second = slag.run_controller(RUST, first["belief"], world, seed=8)
    assert second["termination"] == "goal_reached"
    assert abs(world.q - edge) < 0.02


def test_an_exception_in_on_update_stops_the_run_and_is_raised(prior):
    def broken(update):
        raise ValueError("observer broke at update %d" % update["update"])

    with pytest.raises(ValueError, match="observer broke at update 0"):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.093, seed=5), seed=7, on_update=broken)
    with pytest.raises(TypeError, match="on_update: need a callable"):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.093, seed=5), on_update=3)


class CountingStepEdge(StepEdge):
    """The Python step edge, counting its observation calls."""

    def __init__(self):
        self.calls = 0

    def observe(self, x):
        self.calls += 1
        return super().observe(x)


def test_a_histogram_run_can_skip_negligible_cells(prior):
    exact, skipping = CountingStepEdge(), CountingStepEdge()
    runs = [
        slag.run_controller(model, prior, StepEdgeWorld(0.093, seed=5), seed=7, filter=f)
        for model, f in ((exact, None), (skipping, {"skip_below": 1e-250}))
    ]
    for run in runs:
        assert run["termination"] == "goal_reached"
    # The same run: the skipped cells were negligible throughout.
    assert runs[1]["updates"] == runs[0]["updates"]
    np.testing.assert_allclose(runs[1]["known"], runs[0]["known"], atol=1e-12)
    np.testing.assert_allclose(
        runs[1]["belief"].probabilities, runs[0]["belief"].probabilities, atol=1e-12
    )
    # With fewer calls of the Python model (planning calls it too).
    assert skipping.calls < exact.calls, (skipping.calls, exact.calls)
    with pytest.raises(slag.ConfigError, match="skip_below"):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.093), filter={"skip_below": "x"})
    with pytest.raises(slag.ConfigError, match=r'filter\["skip_below"\].*need a value in \[0, 1\)'):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.093), filter={"skip_below": 1.5})


def test_particle_belief_controller_run():
    rng = np.random.default_rng(0)
    modes = rng.choice([-0.1, 0.1], size=300)
    particles = (modes + 0.03 * rng.standard_normal(300))[:, None]
    belief = slag.ParticleBelief(particles, seed=1)
    assert belief.particles.shape == (300, 1) and abs(belief.weights.sum() - 1) < 1e-12
    run = slag.run_controller(StepEdge(), belief, StepEdgeWorld(-0.1, seed=2), seed=3)
    assert isinstance(run["belief"], slag.ParticleBelief)
    assert run["termination"] in ("goal_reached", "update_limit", "plan_limit")
    assert run["updates"] >= 1


def test_a_particle_beliefs_covariance_is_the_weighted_sample_covariance():
    rng = np.random.default_rng(4)
    particles = rng.standard_normal((500, 2)) @ np.array([[1.0, 0.3], [0.0, 0.5]])
    log_weights = rng.standard_normal(500)
    belief = slag.ParticleBelief(particles, seed=1, log_weights=log_weights)
    w = np.exp(log_weights - log_weights.max())
    w /= w.sum()
    # numpy's, with the weights as probabilities (no small-sample correction).
    expected = np.cov(particles.T, aweights=w, bias=True)
    np.testing.assert_allclose(belief.covariance(), expected, rtol=1e-10, atol=1e-14)


def test_beliefs_print_what_they_hold(prior):
    shown = repr(prior)
    assert shown.startswith("HistogramBelief(bins [200] over [-0.25] to [0.25], mode [")
    particles = slag.ParticleBelief(np.zeros((10, 1)), seed=0)
    assert repr(particles).startswith("ParticleBelief(10 particles, dimension 1, effective sample size 10.0")


@pytest.mark.parametrize("kind", ["histogram", "particle"])
def test_on_update_sees_a_copy_of_each_belief(prior, kind):
    """The callback's belief is the one after the update: its mode is the
    update's `mode`, and after the last update it is the run's final belief."""
    if kind == "particle":
        rng = np.random.default_rng(0)
        start = slag.ParticleBelief((rng.choice([-0.1, 0.1], 200) + 0.03 * rng.standard_normal(200))[:, None], seed=1)
    else:
        start = prior
    seen = []
    run = slag.run_controller(
        RUST, start, StepEdgeWorld(0.093, seed=5), seed=7, settings={"max_updates": 25}, on_update=seen.append
    )
    assert len(seen) == run["updates"]
    for update in seen:
        np.testing.assert_array_equal(update["belief"].mode(), update["mode"])
    final = run["belief"]
    np.testing.assert_array_equal(seen[-1]["belief"].mean(), final.mean())
    # Copies: the first update's belief is not the last's.
    assert not np.array_equal(seen[0]["belief"].mean(), final.mean())


class FixedReadingWorld(StepEdgeWorld):
    """Every reading `z` (5.0: far above anything the sensor can read)."""

    def __init__(self, edge, z=5.0):
        super().__init__(edge)
        self.z = z

    def execute(self, u):
        known, _ = super().execute(u)
        return known, np.array([self.z])


@pytest.mark.parametrize("model", [RUST, StepEdge()])
def test_outliers_make_the_filter_likelihood_the_mixture(prior, model):
    weight, density = 0.05, 2.0

    def first_update(z, outliers):
        return slag.run_controller(
            model,
            prior,
            FixedReadingWorld(0.093, z),
            seed=7,
            outliers=outliers,
            on_update=lambda update: True,  # stop after the first update
        )

    # A reading the states with the edge right of the sensor explain (there
    # it reads the baseline, 0.6): the posterior by hand is the prior times
    # (1 - w) N(z; h, σ²) + w d.
    run = first_update(0.58, (weight, density))
    assert run["updates"] == 1
    q = run["known"][0, 0]
    e = prior.centres[:, 0]
    h = BASELINE - STEP_HEIGHT / (1.0 + np.exp(-(q - e) / STEP_WIDTH))
    gaussian = np.exp(-0.5 * ((0.58 - h) / NOISE_STD) ** 2) / (NOISE_STD * np.sqrt(2 * np.pi))
    assert gaussian.max() > 1.0  # (both terms matter somewhere)
    expected = prior.probabilities * ((1 - weight) * gaussian + weight * density)
    expected /= expected.sum()
    np.testing.assert_allclose(run["belief"].probabilities, expected, rtol=1e-9, atol=1e-300)
    # A reading no state explains moves the plain belief and leaves the
    # robust one at the prior.
    moved = np.abs(first_update(5.0, None)["belief"].probabilities - prior.probabilities).sum()
    kept = np.abs(
        first_update(5.0, (weight, density))["belief"].probabilities - prior.probabilities
    ).sum()
    assert kept < 1e-6 < moved, (kept, moved)
    with pytest.raises(slag.ConfigError, match="outlier weight"):
        slag.run_controller(model, prior, FixedReadingWorld(0.093), outliers=(1.5, 1.0))


def test_edge_mass_is_the_boundary_cells_probability():
    p = np.random.default_rng(3).random((4, 3, 5))
    belief = slag.HistogramBelief([0, 0, 0], [1, 1, 1], [4, 3, 5], probabilities=p)
    inside = np.zeros_like(p, dtype=bool)
    inside[1:-1, 1:-1, 1:-1] = True
    assert belief.edge_mass == pytest.approx(p[~inside].sum() / p.sum(), rel=1e-12)
    assert slag.HistogramBelief([0], [1], [10]).edge_mass == pytest.approx(0.2)


def test_a_run_says_how_many_goal_directed_solves_failed(prior):
    # Three knots (two steps of at most 0.05 per plan): the edge, ~0.4 away,
    # is out of reach of all three plans, whose goal-directed solves fail,
    # and the information plans run instead.
    short = slag.run_controller(
        RUST,
        prior,
        StepEdgeWorld(0.093),
        seed=7,
        settings={"max_plans": 3, "planner": {"horizon": 3}},
    )
    assert short["termination"] == "plan_limit"
    assert short["goal_solves_failed"] == len(short["plans"]) == 3
    assert short["last_goal_status"] != "converged"
    assert not any(p["goal_directed"] for p in short["plans"])
    # With the default horizon every goal-directed solve converges here.
    full = slag.run_controller(RUST, prior, StepEdgeWorld(0.093), seed=7)
    assert full["termination"] == "goal_reached"
    assert full["goal_solves_failed"] == 0 and full["last_goal_status"] == "converged"
    assert all(p["goal_directed"] for p in full["plans"])


def test_the_example_checks_its_derivatives_and_reaches_the_goal(capsys):
    import step_edge

    step_edge.main()
    out = capsys.readouterr().out
    assert out.startswith("goal_reached after "), out
