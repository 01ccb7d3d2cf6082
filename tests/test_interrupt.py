"""Ctrl-C (SIGINT) stops a trial, an experiment or a controller run whose
planning runs in Rust, and raises ``KeyboardInterrupt``, keeping an
experiment's finished trials."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import slag

pytestmark = pytest.mark.skipif(
    not hasattr(signal, "SIGINT") or os.name != "posix", reason="needs POSIX signals"
)


def _sigint():
    os.kill(os.getpid(), signal.SIGINT)


def _time_to_ctrl_c(run):
    """Runs `run` with a SIGINT 0.3 s in; the seconds until it raised
    KeyboardInterrupt."""
    timer = threading.Timer(0.3, _sigint)
    started = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            run()
    finally:
        timer.cancel()
    return time.monotonic() - started


@pytest.fixture(autouse=True)
def _python_handles_sigint():
    """Python's own SIGINT handler (raise KeyboardInterrupt), whatever the
    test runner inherited: a process started in the background by a
    non-interactive shell ignores SIGINT, and Python keeps that."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_a_trial():
    # Hard seed 8 runs ~460 filter updates; the signal comes long before
    # its end, and the trial stops within the plan and the update under way.
    elapsed = _time_to_ctrl_c(lambda: slag.run_trial(seed=8, contingency="hard"))
    # The time scale of this machine and build: the trial's first 40
    # updates (a tenth of it, plans included) run on their own.
    prefix = slag.run_trial(
        {"planner": {"controller": {"max_updates": 40}}}, seed=8, contingency="hard"
    )
    assert prefix.summary["filter_updates"] <= 41
    scale = prefix.summary["wall"]["total_s"]
    assert elapsed < 0.3 + 3.0 * scale, (elapsed, scale)


def test_ctrl_c_stops_an_experiment_and_keeps_its_finished_trials(tmp_path):
    seen = []

    def progress(summary, cached):
        seen.append(summary["seed"])
        if len(seen) == 1:
            _sigint()  # as if Ctrl-C came right after the first trial

    with pytest.raises(KeyboardInterrupt):
        slag.run_experiment(
            out=tmp_path, trials=4, contingencies=["easy"], jobs=1, progress=progress
        )
    assert seen == [0]
    assert sorted(p.name for p in (tmp_path / "trials").iterdir()) == ["easy-0.json"]
    # A re-run finds it finished.
    cached = []
    slag.run_experiment(
        out=tmp_path,
        trials=1,
        contingencies=["easy"],
        progress=lambda s, c: cached.append(c),
    )
    assert cached == [True]


def test_ctrl_c_stops_planning_with_a_rust_model():
    # A Rust model plans without calling back into Python: the run asks
    # for signals between SQP iterations. One plan this size (300 knots, 20
    # samples) takes ~200 iterations, half a minute here.
    from step_edge import StepEdgeWorld, histogram_prior

    planner = {"horizon": 300, "samples": 20}
    world = StepEdgeWorld(0.093, seed=5)
    # The time scale of this machine and build: five iterations of it.
    started = time.monotonic()
    slag.create_plan(
        slag.StepEdgeModel(),
        histogram_prior(),
        world.known_state(),
        settings={**planner, "sqp": {"max_iterations": 5}},
        seed=7,
    )
    scale = time.monotonic() - started
    elapsed = _time_to_ctrl_c(
        lambda: slag.run_controller(
            slag.StepEdgeModel(),
            histogram_prior(),
            world,
            settings={"planner": planner},
            seed=7,
        )
    )
    assert elapsed < 0.3 + scale, (elapsed, scale)


@pytest.mark.parametrize("call", ["create_plan", "solve_dirtran"])
def test_ctrl_c_stops_a_plan_or_a_solve_with_a_rust_model(call):
    from step_edge import START, histogram_prior

    planner = {"horizon": 300, "samples": 20}
    model = slag.StepEdgeModel()
    if call == "create_plan":

        def run(**sqp):
            slag.create_plan(
                model,
                histogram_prior(),
                [START],
                settings={**planner, "sqp": sqp},
                seed=7,
            )

    else:
        plan = slag.create_plan(
            model,
            histogram_prior(),
            [START],
            settings={"horizon": 300, "samples": 20, "sqp": {"max_iterations": 1}},
            seed=7,
        )
        samples = np.asarray(plan["samples"])

        def run(**sqp):
            slag.solve_dirtran(model, samples, horizon=300, sqp=sqp)

    started = time.monotonic()
    run(max_iterations=5)
    scale = time.monotonic() - started
    elapsed = _time_to_ctrl_c(run)
    assert elapsed < 0.3 + scale, (elapsed, scale)
