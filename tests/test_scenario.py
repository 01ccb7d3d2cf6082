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


def test_an_infinite_setting_round_trips_and_a_nan_names_its_field():
    # `max_tip_depth_m = inf` is the documented "no limit" (TOML has inf;
    # the Python patch and dict used to pass through JSON, which has not).
    config = slag.Config({"planner": {"max_tip_depth_m": float("inf")}})
    assert config.to_dict()["planner"]["max_tip_depth_m"] == float("inf")
    assert slag.Config(config.to_dict()) == config
    assert slag.Config.from_toml("[planner]\nmax_tip_depth_m = inf\n") == config
    assert config != slag.Config()
    with pytest.raises(slag.ConfigError, match=r"planner\.max_tip_depth_m"):
        slag.Config({"planner": {"max_tip_depth_m": float("nan")}})
    with pytest.raises(slag.ConfigError, match=r"planner\.max_tip_depth_m"):
        slag.Config({"planner": {"max_tip_depth_m": np.float64("-inf")}})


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
        ({"scenario": {"laser": {"fov_rad": 3.5}}}, "scenario.laser.fov_rad"),
        ({"scenario": {"geometry": {"box_width_m": {"min": -0.1}}}}, "scenario.geometry.box_width_m"),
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
    # A configuration that is not a dict says what it got.
    with pytest.raises(slag.ConfigError, match="must be a dict .* got str"):
        slag.Config("planner.action_repeat = 2")
    with pytest.raises(slag.ConfigError, match="got list"):
        slag.Config().patched([1, 2])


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


COORDINATES = ("s", "dx", "dy", "dtheta")


def test_truth_traces_have_documented_shapes(short_trial):
    r = short_trial
    n = len(r)
    for name, shape in [
        ("time_s", (n,)),
        ("true_target_corner", (n, 2)),
        ("true_target_angle", (n,)),
        ("true_occluder_corner", (n, 2)),
        ("true_occluder_angle", (n,)),
    ]:
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64, name
        assert a.shape == shape, name
        assert np.all(np.isfinite(a)), name
    push = r.pushing_occluder
    assert isinstance(push, np.ndarray) and push.dtype == np.bool_ and push.shape == (n,)
    assert not push[0], "no push before the first scan"


def test_time_advances_one_control_step_per_update(short_trial):
    dt = slag.Config({"planner": {"controller": {"max_updates": 30}}}).to_dict()["scenario"]["control"]["dt_s"]
    t = short_trial.time_s
    assert t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), dt, rtol=0, atol=1e-9)
    np.testing.assert_allclose(t, dt * np.arange(len(t)), rtol=0, atol=1e-9)


def test_time_step_follows_the_config():
    config = slag.Config({"scenario": {"control": {"dt_s": 0.05}}, "planner": {"controller": {"max_updates": 4}}})
    r = slag.run_trial(config, 0, contingency="easy")
    assert len(r) >= 2
    np.testing.assert_allclose(np.diff(r.time_s), 0.05, rtol=0, atol=1e-9)


def test_marginals_are_distributions_over_the_grid(short_trial):
    r = short_trial
    n = len(r)
    grid = r.config.to_dict()["scenario"]["filter"]["grid"]
    marginals = r.marginals
    centres = r.marginal_centres()
    assert set(marginals) == set(COORDINATES) == set(centres)
    for name, key in zip(COORDINATES, ("s_m", "dx_m", "dy_m", "dtheta_rad")):
        axis = grid[key]
        p = marginals[name]
        assert isinstance(p, np.ndarray) and p.dtype == np.float64
        assert p.shape == (n, axis["bins"]), name
        assert np.all(p >= 0), name
        np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=0, atol=1e-9, err_msg=name)
        # Bin centres recomputed from the grid's bounds and bin count.
        width = (axis["max"] - axis["min"]) / axis["bins"]
        expected = axis["min"] + width * (np.arange(axis["bins"]) + 0.5)
        assert centres[name].shape == (axis["bins"],)
        np.testing.assert_allclose(centres[name], expected, rtol=0, atol=1e-12, err_msg=name)


def test_marginal_centres_need_a_known_config(short_trial):
    bare = slag.TrialResult.from_json(short_trial.to_json())
    assert bare.config is None
    with pytest.raises(slag.ConfigError, match="config"):
        bare.marginal_centres()
    given = bare.marginal_centres(slag.Config({"planner": {"controller": {"max_updates": 30}}}))
    for name in COORDINATES:
        np.testing.assert_array_equal(given[name], short_trial.marginal_centres()[name])
    coarse = {"scenario": {"filter": {"grid": {"s_m": {"min": -0.12, "max": 0.12, "bins": 10}}}}}
    with pytest.raises(slag.DimensionError, match="bins"):
        bare.marginal_centres(coarse)


def test_marginal_mode_is_consistent_with_the_map(short_trial):
    # The MAP of the 4-D histogram is a cell centre: each of its coordinates
    # is one of its axis's bin centres.
    r = short_trial
    centres = r.marginal_centres()
    for d, name in enumerate(COORDINATES):
        dist = np.abs(r.map_estimate[:, d, None] - centres[name][None, :]).min(axis=1)
        assert np.all(dist < 1e-9), name


def test_scene_and_line_are_dicts(short_trial):
    scene, line = short_trial.scene, short_trial.line
    assert scene["contingency"] == "hard"
    for box, anchor in (("target", "front_left"), ("occluder", "front_right")):
        assert scene[box]["anchor"] == anchor
        assert isinstance(scene[box]["corner"], np.ndarray) and scene[box]["corner"].shape == (2,)
        assert isinstance(scene[box]["angle_rad"], float)
    for size in ("target_size", "occluder_size"):
        assert scene[size]["width_m"] > 0 and scene[size]["depth_m"] > 0
    assert isinstance(line["origin"], np.ndarray) and line["origin"].shape == (2,)
    assert isinstance(line["angle_rad"], float)
    # The same numbers as the JSON form.
    raw = json.loads(short_trial.to_json())
    np.testing.assert_array_equal(scene["target"]["corner"], raw["scene"]["target"]["corner"])
    np.testing.assert_array_equal(line["origin"], raw["line"]["origin"])
    assert line["angle_rad"] == raw["line"]["angle_rad"]


def test_relocalisations_are_listed_with_their_lines(short_trial):
    assert short_trial.relocalisations == []
    # Hard seed 324 pushes its target 5.9 cm; re-localising (the default),
    # it refits the face.
    r = slag.run_trial(None, 324, contingency="hard")
    assert r.relocalisations, "no re-localisation"
    raw = json.loads(r.to_json())["relocalisations"]
    assert len(raw) == len(r.relocalisations)
    for ours, theirs in zip(r.relocalisations, raw):
        assert 1 <= ours["after_update"] < r.summary["filter_updates"]
        assert ours["after_update"] == theirs["after_update"]
        np.testing.assert_array_equal(ours["line"]["origin"], theirs["line"]["origin"])
        assert ours["line"]["angle_rad"] == theirs["line"]["angle_rad"]
    assert r.summary["success"]


def test_first_update_truth_is_the_scene(short_trial):
    r = short_trial
    scene = r.scene
    np.testing.assert_array_equal(r.true_target_corner[0], scene["target"]["corner"])
    assert r.true_target_angle[0] == scene["target"]["angle_rad"]
    np.testing.assert_array_equal(r.true_occluder_corner[0], scene["occluder"]["corner"])
    assert r.true_occluder_angle[0] == scene["occluder"]["angle_rad"]


def test_map_error_is_the_map_corners_distance_to_the_true_corner(short_trial):
    # BeliefGeometry::target_corner: the target's front-left corner is at
    # `s` along the fitted front line, origin + s (cos a, sin a).
    r = short_trial
    line = r.line
    a = line["angle_rad"]
    s = r.map_estimate[:, 0]
    map_corner = line["origin"][None, :] + s[:, None] * np.array([np.cos(a), np.sin(a)])[None, :]
    expected = np.linalg.norm(map_corner - r.true_target_corner, axis=1)
    np.testing.assert_allclose(r.map_error_m, expected, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def pushing_trial():
    # Hard case, seed 5: the paddle reaches the occluder at update 96 and
    # pushes it 8 mm in two contacts by update 101 (a couple of seconds in
    # the dev build).
    config = slag.Config({"planner": {"controller": {"max_updates": 100}}})
    return slag.run_trial(config, 5, contingency="hard")


def rising_edges(flags):
    return int(np.sum(np.diff(np.concatenate([[0], flags.astype(int)])) == 1))


def test_pushes_are_the_rising_edges_of_pushing_occluder(short_trial, pushing_trial):
    # summary["pushes"] counts episodes of paddle-occluder contact.
    for r in (short_trial, pushing_trial):
        assert rising_edges(r.pushing_occluder) == r.summary["pushes"]


def test_the_occluder_moves_when_pushed(pushing_trial):
    r = pushing_trial
    push = r.pushing_occluder
    # (If a change of the planner makes this trial stop pushing, pick
    # another seed: the test must see a push.)
    assert push.any(), "the fixture's trial no longer pushes the occluder"
    first = int(np.flatnonzero(push)[0])
    assert first >= 1
    occluder = r.true_occluder_corner
    # Untouched, the occluder stays where the scene put it...
    np.testing.assert_allclose(occluder[:first], occluder[0][None, :].repeat(first, axis=0), rtol=0, atol=1e-9)
    # ...and pushing moves it (the target's true pose is tracked too).
    assert np.linalg.norm(occluder[-1] - occluder[0]) > 1e-4
    assert np.all(np.isfinite(r.true_target_corner))


def test_trial_result_pickles(short_trial):
    again = pickle.loads(pickle.dumps(short_trial))
    assert again == short_trial
    np.testing.assert_array_equal(again.map_error_m, short_trial.map_error_m)
    assert again.config == short_trial.config
    for name in COORDINATES:
        np.testing.assert_array_equal(again.marginals[name], short_trial.marginals[name])
        np.testing.assert_array_equal(again.marginal_centres()[name], short_trial.marginal_centres()[name])
    np.testing.assert_array_equal(again.pushing_occluder, short_trial.pushing_occluder)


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
    easy = out["summary"]["contingencies"]["easy"]
    # One trial: the Wilson interval of 0 / 1 is [0, 0.79], of 1 / 1 [0.21, 1].
    expected = [0.2065, 1.0] if easy["success_rate"] == 1.0 else [0.0, 0.7935]
    assert easy["success_interval_95"] == pytest.approx(expected, abs=1e-4)
    claims = out["summary"]["paper_claims"]
    assert [c["claim"].split()[:3] for c in claims[:2]] == [["every", "easy", "trial"], ["every", "hard", "trial"]]
    assert claims[0]["holds"] == (easy["success_rate"] == 1.0)
    assert claims[1]["holds"] is None  # no hard trial ran
    assert (tmp_path / "summary.json").exists()
    seen.clear()
    slag.run_experiment(config, out=tmp_path, trials=1, contingencies=["easy"], progress=lambda s, c: seen.append(c))
    assert seen == [True], "a re-run skips finished trials"


def test_experiment_runs_the_seeds_from_first_seed(tmp_path):
    config = {"planner": {"controller": {"max_updates": 10}}}
    out = slag.run_experiment(config, out=tmp_path, trials=2, first_seed=4, contingencies=["easy"])
    assert [t["seed"] for t in out["trials"]] == [4, 5]
    alone = slag.run_trial(config, 5, contingency="easy")
    assert out["trials"][1]["final_error_m"] == alone.summary["final_error_m"]
    assert (tmp_path / "trials" / "easy-4.json").exists()


def test_experiment_refuses_a_directory_of_another_configuration(tmp_path):
    config = {"planner": {"controller": {"max_updates": 5}}}
    slag.run_experiment(config, out=tmp_path, trials=1, contingencies=["easy"], jobs=1)
    other = {"planner": {"controller": {"max_updates": 6}}}
    with pytest.raises(slag.ConfigError, match="max_updates"):
        slag.run_experiment(other, out=tmp_path, trials=1, contingencies=["easy"], jobs=1)
    assert json.loads((tmp_path / "config.json").read_text())["planner"]["controller"]["max_updates"] == 5


def test_a_resumed_record_that_is_not_its_trials_runs_again_with_a_warning(tmp_path):
    config = {"planner": {"controller": {"max_updates": 5}}}
    first = slag.run_experiment(config, out=tmp_path, trials=1, contingencies=["easy"], jobs=1)
    record = tmp_path / "trials" / "easy-0.json"
    edited = json.loads(record.read_text())
    edited["seed"] = 5
    record.write_text(json.dumps(edited))
    with pytest.warns(RuntimeWarning, match="easy-0.json"):
        again = slag.run_experiment(config, out=tmp_path, trials=1, contingencies=["easy"], jobs=1)
    assert [t["seed"] for t in again["trials"]] == [0]
    assert again["trials"][0]["final_error_m"] == first["trials"][0]["final_error_m"]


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
