"""Bad arguments to the Python API: each raises the documented exception
type, whose message names the argument the user passed."""

import math
import pickle

import numpy as np
import pytest

import slag
from step_edge import START, StepEdge, StepEdgeWorld, histogram_prior

RUST = slag.StepEdgeModel()


@pytest.fixture(scope="module")
def prior():
    return histogram_prior()


# -- create_plan's goal_radius and goal_probability --------------------------


@pytest.mark.parametrize("omega", [math.nan, -1.0, 0.0, 1.5, 2.0, math.inf])
@pytest.mark.parametrize("model", [RUST, StepEdge()], ids=["rust", "python"])
def test_create_plan_rejects_a_bad_goal_probability(prior, model, omega):
    with pytest.raises(slag.ConfigError, match=r"goal_probability.*need 0 < ω ≤ 1"):
        slag.create_plan(model, prior, [START], goal_probability=omega)


@pytest.mark.parametrize("radius", [-0.01, 0.0, math.nan, math.inf])
def test_create_plan_rejects_a_bad_goal_radius(prior, radius):
    with pytest.raises(slag.ConfigError, match=r"goal_radius.*need r > 0"):
        slag.create_plan(RUST, prior, [START], goal_radius=radius)


def test_create_plan_checks_the_goal_as_run_controller_does(prior):
    """The same message for the same bad ω, whichever function is given it."""
    with pytest.raises(slag.ConfigError) as by_plan:
        slag.create_plan(RUST, prior, [START], goal_probability=1.5)
    with pytest.raises(slag.ConfigError) as by_controller:
        slag.run_controller(RUST, prior, StepEdgeWorld(0.1), settings={"goal_probability": 1.5})
    assert str(by_plan.value) == str(by_controller.value)


def test_create_plan_accepts_the_edges_of_the_goal_range(prior):
    plan = slag.create_plan(RUST, prior, [START], goal_probability=1.0, goal_radius=0.5)
    assert plan["actions"].ndim == 2


# -- non-negative integer arguments -------------------------------------------


def _particles():
    return np.linspace(-0.2, 0.2, 20)[:, None]


NEGATIVE_INTEGER_ARGUMENTS = [
    ("seed", lambda: slag.run_trial(None, -1)),
    ("seed", lambda: slag.run_trial(None, seed=-5)),
    ("seed", lambda: slag.create_plan(RUST, histogram_prior(), [START], seed=-1)),
    ("seed", lambda: slag.run_controller(RUST, histogram_prior(), object(), seed=-1)),
    ("seed", lambda: slag.ParticleBelief(_particles(), seed=-1)),
    ("trials", lambda: slag.run_experiment(out="unused", trials=-1)),
    ("first_seed", lambda: slag.run_experiment(out="unused", first_seed=-1)),
    ("jobs", lambda: slag.run_experiment(out="unused", jobs=-1)),
    ("horizon", lambda: slag.solve_dirtran(RUST, np.zeros((2, 2)), horizon=-1)),
]


@pytest.mark.parametrize(
    "name, call",
    NEGATIVE_INTEGER_ARGUMENTS,
    ids=[f"{n}-{i}" for i, (n, _) in enumerate(NEGATIVE_INTEGER_ARGUMENTS)],
)
def test_a_negative_count_or_seed_is_a_config_error_naming_it(name, call, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # (run_experiment must not get as far as writing)
    with pytest.raises(slag.ConfigError, match=rf"^{name}: need a non-negative integer, got -\d"):
        call()
    assert not (tmp_path / "unused").exists()


def test_an_experiment_of_no_trials_is_a_config_error(tmp_path):
    out = tmp_path / "none"
    with pytest.raises(slag.ConfigError, match="trials"):
        slag.run_experiment(out=str(out), trials=0)
    assert not out.exists()


def test_a_seed_too_large_for_64_bits_is_a_config_error():
    with pytest.raises(slag.ConfigError, match=r"^seed: need a non-negative integer below 2\*\*64"):
        slag.run_trial(None, 2**64)


def test_a_seed_that_is_not_an_integer_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="^seed: need a non-negative integer, got float"):
        slag.run_trial(None, 1.5)
    with pytest.raises(TypeError, match="^bins: need a sequence of positive integers"):
        slag.HistogramBelief([0], [1], "ab")


@pytest.mark.parametrize("bad", [-2, 0])
def test_a_bin_count_below_one_says_it_needs_a_positive_integer(bad):
    with pytest.raises(slag.ConfigError, match=rf"^bins\[1\]: need a positive integer .*got {bad}\n"):
        slag.HistogramBelief([0, 0], [1, 1], [4, bad])


def test_numpy_integers_are_accepted_as_seeds_and_counts():
    belief = slag.ParticleBelief(_particles(), seed=np.int64(3))
    assert len(belief) == 20
    h = slag.HistogramBelief([0], [1], np.array([4]))
    assert h.bins == [4]


# -- the exception hierarchy --------------------------------------------------


@pytest.mark.parametrize("name", ["ConfigError", "DimensionError", "NonFiniteError"])
def test_bad_input_errors_are_value_errors_and_slag_errors(name):
    cls = getattr(slag, name)
    assert issubclass(cls, slag.SlagError)
    assert issubclass(cls, ValueError)
    assert cls.__module__ == "slag"
    assert getattr(slag._slag, name) is cls
    again = pickle.loads(pickle.dumps(cls("a message")))
    assert type(again) is cls and str(again) == "a message"


@pytest.mark.parametrize("name", ["ModelError", "BeliefError", "SolverError", "SimulationError"])
def test_failures_are_slag_errors_but_not_value_errors(name):
    cls = getattr(slag, name)
    assert issubclass(cls, slag.SlagError)
    assert not issubclass(cls, ValueError)


def test_except_value_error_catches_bad_input_raised_by_the_core():
    with pytest.raises(ValueError, match="contingency"):
        slag.run_trial(None, 0, contingency="medium")
    with pytest.raises(ValueError, match="x0"):
        slag.minimize(lambda x: float(x @ x), [np.nan, 1.0])
    with pytest.raises(ValueError, match="centre"):
        slag.HistogramBelief([0], [1], [4]).ball_probability([0.5, 0.5], 0.1)


# -- Config.load of a file that cannot be read --------------------------------


def test_loading_a_missing_file_is_file_not_found_error(tmp_path):
    missing = tmp_path / "nonexistent.toml"
    with pytest.raises(FileNotFoundError) as e:
        slag.Config.load(missing)
    assert not isinstance(e.value, slag.SlagError)
    assert e.value.filename == str(missing)
    assert "nonexistent.toml" in str(e.value)


def test_loading_a_directory_is_an_os_error(tmp_path):
    with pytest.raises(OSError) as e:
        slag.Config.load(tmp_path)
    assert e.value.filename == str(tmp_path)


def test_loading_text_that_is_not_utf8_is_a_config_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"# caf\xe9\n")
    with pytest.raises(slag.ConfigError, match="latin1.toml: not UTF-8"):
        slag.Config.load(path)


def test_config_load_and_package_docs_say_a_file_error_is_an_os_error():
    assert "FileNotFoundError" in slag.Config.load.__doc__
    assert "FileNotFoundError" in slag.__doc__
    assert "ValueError" in slag.__doc__


# -- minimize names x0 ----------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_minimize_names_x0_for_a_non_finite_start(bad):
    calls = []

    def objective(x):
        calls.append(x)
        return float(x @ x)

    with pytest.raises(slag.NonFiniteError, match=r"non-finite value .* in x0$"):
        slag.minimize(objective, [bad, 1.0])
    assert not calls, "the objective must not be called at a non-finite start"


def test_minimize_checks_x0_before_counting_constraint_rows():
    def constraint(x):
        raise AssertionError("called with a non-finite x0")

    with pytest.raises(slag.NonFiniteError, match="x0"):
        slag.minimize(
            lambda x: float(x @ x),
            [np.nan, 1.0],
            equalities=(constraint, constraint),
        )


# -- ball_probability's radius ----------------------------------------------------


BELIEFS = {
    "histogram": lambda: slag.HistogramBelief([0.0], [1.0], [10]),
    "particle": lambda: slag.ParticleBelief(np.linspace(0.05, 0.95, 10)[:, None]),
}


@pytest.mark.parametrize("kind", BELIEFS)
@pytest.mark.parametrize("radius", [-0.1, -1e-300, math.nan, math.inf, -math.inf])
def test_ball_probability_rejects_a_negative_or_non_finite_radius(kind, radius):
    belief = BELIEFS[kind]()
    with pytest.raises(slag.ConfigError, match="^invalid value for `radius`: need a finite radius ≥ 0"):
        belief.ball_probability([0.5], radius)


@pytest.mark.parametrize("kind", BELIEFS)
def test_ball_probability_of_a_good_radius_still_works(kind):
    belief = BELIEFS[kind]()
    assert belief.ball_probability([0.5], 0.0) == pytest.approx(0.0)
    assert belief.ball_probability([0.5], 0.21) == pytest.approx(0.4)
    assert belief.ball_probability([0.5], 10.0) == pytest.approx(1.0)


@pytest.mark.parametrize("kind", BELIEFS)
def test_ball_probability_rejects_a_non_finite_centre(kind):
    with pytest.raises(slag.NonFiniteError, match="centre"):
        BELIEFS[kind]().ball_probability([np.nan], 0.1)


# -- settings given as lists instead of dicts --------------------------------
# serde reads a list in a struct's place by position ([4, 8] as samples = 4,
# horizon = 8): each is refused, naming where the dict was needed.


def test_settings_that_are_not_a_dict_are_a_type_error(prior):
    with pytest.raises(TypeError, match=r"planner settings: need a dict of settings, got list"):
        slag.create_plan(RUST, prior, [START], settings=[4, 8])
    with pytest.raises(TypeError, match=r"SQP settings: need a dict of settings, got list"):
        slag.minimize(lambda x: float(x @ x), [1.0], settings=[1])
    with pytest.raises(TypeError, match=r"histogram filter settings: need a dict"):
        slag.create_plan(RUST, prior, [START], filter=[0.5])
    with pytest.raises(TypeError, match=r"controller settings: need a dict of settings, got tuple"):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.0), settings=(("samples", 3),))


def test_a_list_in_place_of_a_nested_group_is_a_type_error_naming_it(prior):
    with pytest.raises(TypeError, match=r"`planner` is a group of settings: need a dict, got a list"):
        slag.run_controller(RUST, prior, StepEdgeWorld(0.0), settings={"planner": [4, 8]})
    with pytest.raises(TypeError, match=r"`sqp` is a group of settings"):
        slag.create_plan(RUST, prior, [START], settings={"sqp": [10]})


def test_a_config_patch_with_a_list_in_place_of_a_table_names_it():
    with pytest.raises(slag.ConfigError, match=r"planner.*table of settings.*array"):
        slag.Config({"planner": [4, 8]})
    with pytest.raises(slag.ConfigError, match=r"scenario\.laser.*table of settings"):
        slag.Config({"scenario": {"laser": [60]}})


def test_a_bad_skip_below_is_named_by_its_key(prior):
    with pytest.raises(slag.ConfigError, match=r'filter\["skip_below"\].*need a value in \[0, 1\), got -1'):
        slag.create_plan(RUST, prior, [START], filter={"skip_below": -1})


# -- default_settings ---------------------------------------------------------


@pytest.mark.parametrize("kind", ["controller", "planner", "sqp", "particle_filter", "histogram_filter"])
def test_docs_settings_md_documents_exactly_the_keys_of_default_settings(kind):
    defaults = slag.default_settings(kind)
    assert isinstance(defaults, dict) and defaults
    # The hand-written table and the settings the core accepts agree.
    documented = _documented_keys(kind)
    assert documented == set(defaults), f"docs/settings.md `{kind}` table: {documented ^ set(defaults)}"


def test_default_settings_round_trip_through_the_functions(prior):
    plan = slag.create_plan(RUST, prior, [START], settings=slag.default_settings("planner"))
    assert plan["samples"].shape[0] == slag.default_settings("planner")["samples"]
    controller = slag.default_settings("controller")
    assert controller["planner"] == slag.default_settings("planner")
    controller["max_updates"] = 3
    run = slag.run_controller(RUST, prior, StepEdgeWorld(0.0), settings=controller)
    assert run["updates"] <= 3


def test_default_settings_of_an_unknown_kind_is_a_config_error():
    with pytest.raises(slag.ConfigError, match=r'kind: need "controller", .* got "plan"'):
        slag.default_settings("plan")


def _documented_keys(kind):
    """The keys of docs/settings.md's table for `kind` (its first column)."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "settings.md").read_text()
    section = re.search(rf"<!-- keys: {kind} -->\n(.*?)(?:\n\n|\Z)", text, re.S)
    assert section, f"docs/settings.md has no table for {kind}"
    rows = [line for line in section.group(1).splitlines() if line.startswith("| `")]
    return {re.match(r"\| `([a-z_]+)`", row).group(1) for row in rows}


# -- messages that name what is wrong ------------------------------------------


def test_an_objective_of_one_element_arrays_is_read_as_its_value():
    scalar = slag.minimize(lambda x: float((x[0] - 1.0) ** 2), [0.0])
    array = slag.minimize(lambda x: np.array([(x[0] - 1.0) ** 2]), [0.0])
    assert array.status == scalar.status == "converged"
    assert array.x[0] == scalar.x[0]


@pytest.mark.parametrize(("value", "shown"), [(None, "NoneType"), (np.zeros(2), "ndarray of shape \\(2,\\)")])
def test_an_objective_that_returns_no_number_is_a_type_error_saying_so(value, shown):
    with pytest.raises(TypeError, match=rf"objective f\(x\) must return a real number, got {shown}"):
        slag.minimize(lambda x: value, [0.0])


def test_a_non_finite_known_state_is_named_known(prior):
    with pytest.raises(slag.NonFiniteError, match=r"in known$"):
        slag.create_plan(StepEdge(), prior, [math.nan])


def test_nan_action_bounds_say_they_need_numbers(prior):
    class NanBounds(StepEdge):
        action_bounds = ([math.nan], [0.1])

    with pytest.raises(slag.ConfigError, match=r"action bounds\[0\].*need numbers"):
        slag.create_plan(NanBounds(), prior, [START])
