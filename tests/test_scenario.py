"""The box scenario from Python: configuration, one trial (checked against
the CLI), pickling, the experiment."""

import json
import os
import pathlib
import pickle
import shutil
import subprocess

import numpy as np
import pytest

import slag

ROOT = pathlib.Path(__file__).resolve().parent.parent


def cli_binary():
    """The `slag` binary: $SLAG_CLI, else the workspace's debug build, brought
    up to date with this checkout's sources by `cargo build` (a no-op after
    `cargo test --workspace`; a stale binary would compare other code)."""
    if os.environ.get("SLAG_CLI"):
        return os.environ["SLAG_CLI"]
    if shutil.which("cargo") is None:
        return shutil.which("slag")
    subprocess.run(["cargo", "build", "--quiet", "-p", "slag-cli"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "slag")


def test_defaults_round_trip_through_toml_and_dict():
    config = slag.Config()
    assert slag.Config.from_toml(config.to_toml()) == config
    assert slag.Config(config.to_dict()) == config
    assert slag.default_config_toml() == config.to_toml()


def test_patch_keeps_the_other_defaults():
    config = slag.Config({"planner": {"controller": {"max_updates": 30}}})
    d = config.to_dict()
    assert d["planner"]["controller"]["max_updates"] == 30
    default = slag.Config().to_dict()
    # The rest of the table keeps the *box planner's* defaults.
    assert d["planner"]["controller"]["divergence"] == default["planner"]["controller"]["divergence"]
    assert config.patched({"planner": {"action_repeat": 2}}).to_dict()["planner"]["controller"]["max_updates"] == 30


def test_load_from_file(short_config_file):
    config = slag.Config.load(short_config_file)
    assert config.to_dict()["planner"]["controller"]["max_updates"] == 30


@pytest.mark.parametrize(
    "patch, field",
    [
        ({"planner": {"action_repeat": 0}}, "planner.action_repeat"),
        ({"planner": {"no_such_key": 1}}, "no_such_key"),
        ({"planner": {"controller": {"goal_probability": 2.0}}}, "goal_probability"),
        ({"planner": {"action_repeat": "five"}}, "action_repeat"),
        ({"planner": {"action_repeat": None}}, "planner.action_repeat"),
    ],
)
def test_bad_config_values_raise_config_error_naming_the_field(patch, field):
    with pytest.raises(slag.ConfigError, match=field.replace(".", r"\.")):
        slag.Config(patch)


def test_bad_toml_and_contingency():
    with pytest.raises(slag.ConfigError):
        slag.Config.from_toml("[planner\n")
    with pytest.raises(slag.ConfigError, match="contingency"):
        slag.run_trial(None, 0, contingency="medium")
    assert issubclass(slag.ConfigError, slag.SlagError)


@pytest.fixture(scope="module")
def short_trial():
    config = slag.Config({"planner": {"controller": {"max_updates": 30}}})
    return slag.run_trial(config, 1, contingency="hard")


def test_trial_traces_are_numpy_arrays(short_trial):
    r = short_trial
    n = len(r)
    assert n == r.summary["filter_updates"]
    for name, shape in [
        ("map_error_m", (n,)),
        ("goal_probability", (n,)),
        ("update", (n,)),
        ("tip", (n, 2)),
        ("map_estimate", (n, 4)),
        ("hypothesis", (n, 4)),
    ]:
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64, name
        assert a.shape == shape, name
    assert r.scans.ndim == 2 and r.scans.shape[0] == n
    assert np.all(np.isfinite(r.map_error_m))
    assert np.all((r.goal_probability >= 0) & (r.goal_probability <= 1))
    assert np.isnan(r.hypothesis[0]).all(), "no plan before the first scan"
    plan = r.plans[0]
    assert plan["actions"].shape[1] == 2 and plan["samples"].shape[1] == 6
    assert r.summary["contingency"] == "hard" and r.summary["seed"] == 1


def test_trial_result_pickles(short_trial):
    again = pickle.loads(pickle.dumps(short_trial))
    assert again == short_trial
    np.testing.assert_array_equal(again.map_error_m, short_trial.map_error_m)


def test_trial_is_a_function_of_config_and_seed(short_trial):
    config = slag.Config({"planner": {"controller": {"max_updates": 30}}})
    again = slag.run_trial(config, 1, contingency="hard")
    np.testing.assert_array_equal(again.map_error_m, short_trial.map_error_m)
    np.testing.assert_array_equal(again.scans, short_trial.scans)


def test_trial_matches_the_cli(tmp_path, short_config_file):
    cli = cli_binary()
    if cli is None:
        pytest.skip("no slag binary built (cargo build -p slag-cli), and SLAG_CLI unset")
    out = tmp_path / "trial.json"
    subprocess.run(
        [cli, "trial", "--contingency", "hard", "--seed", "1", "--config", str(short_config_file), "--json", str(out)],
        check=True,
        capture_output=True,
    )
    from_cli = json.loads(out.read_text())
    ours = slag.run_trial(slag.Config.load(short_config_file), 1, contingency="hard")
    mine = json.loads(ours.to_json())
    for d in (from_cli, mine):
        d["summary"].pop("wall")
    assert mine == from_cli
    cli_result = slag.TrialResult.from_json(out.read_text())
    np.testing.assert_array_equal(cli_result.map_error_m, ours.map_error_m)
    np.testing.assert_array_equal(cli_result.tip, ours.tip)


def test_experiment_writes_and_resumes(tmp_path):
    config = {"planner": {"controller": {"max_updates": 10}}}
    seen = []
    out = slag.run_experiment(
        config,
        out=tmp_path,
        trials=1,
        contingencies=["easy"],
        jobs=1,
        progress=lambda summary, cached: seen.append((summary["seed"], cached)),
    )
    assert seen == [(0, False)]
    assert len(out["trials"]) == 1 and "easy" in out["summary"]["contingencies"]
    assert (tmp_path / "summary.json").exists()
    seen.clear()
    slag.run_experiment(config, out=tmp_path, trials=1, contingencies=["easy"], progress=lambda s, c: seen.append(c))
    assert seen == [True], "a re-run skips finished trials"


def test_progress_callback_exception_propagates(tmp_path):
    def progress(summary, cached):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        slag.run_experiment(
            {"planner": {"controller": {"max_updates": 5}}},
            out=tmp_path,
            trials=1,
            contingencies=["easy"],
            progress=progress,
        )


def test_gil_is_released_during_a_trial():
    import threading
    import time

    config = slag.Config({"planner": {"controller": {"max_updates": 10}}})
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    start = time.perf_counter()
    slag.run_trial(config, 0)
    elapsed = time.perf_counter() - start
    done.set()
    t.join()
    during = [x for x in ticks if start < x < start + elapsed]
    assert len(during) > 10, "another Python thread ran while the trial did"
