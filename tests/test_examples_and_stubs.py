"""examples/hard_trial.py draws the configuration's own goal threshold,
and the type stubs document the functions as the runtime does."""

import ast
import pathlib
import re
import sys

import pytest

import slag

STUBS = pathlib.Path(slag.__file__).resolve().parent / "_slag.pyi"


def test_hard_trial_draws_the_configurations_goal_threshold(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.figure

    import hard_trial

    omega = 0.9  # (not the default 0.99, nor the paper's 0.5)
    config = tmp_path / "short.toml"
    config.write_text(f"[planner.controller]\nmax_updates = 20\ngoal_probability = {omega}\n")
    saved = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda fig, *a, **k: saved.append(fig))
    monkeypatch.setattr(
        sys, "argv", ["hard_trial.py", "--config", str(config), "--out", str(tmp_path / "f.png")]
    )
    hard_trial.main()

    (fig,) = saved
    ax_theta = fig.axes[2]
    horizontal = [
        line for line in ax_theta.get_lines() if len(set(line.get_ydata())) == 1 and len(line.get_xdata()) == 2
    ]
    assert [line.get_ydata()[0] for line in horizontal] == [omega]
    assert "ω" in horizontal[0].get_label() and "0.9" in horizontal[0].get_label()
    legend = ax_theta.get_legend()
    assert legend is not None
    assert any("0.9" in t.get_text() for t in legend.get_texts())


def test_hard_trial_reads_the_default_threshold_from_the_config():
    import hard_trial

    default = slag.Config().to_dict()["planner"]["controller"]["goal_probability"]
    assert hard_trial.goal_threshold(slag.Config()) == default
    patched = slag.Config({"planner": {"controller": {"goal_probability": 0.75}}})
    assert hard_trial.goal_threshold(patched) == 0.75


def _stub_functions():
    tree = ast.parse(STUBS.read_text())
    return {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}


def _first_paragraph(doc):
    """The first paragraph, without reST/Markdown backticks, on one line."""
    paragraph = doc.strip().split("\n\n")[0]
    return re.sub(r"\s+", " ", paragraph.replace("`", "")).strip()


@pytest.mark.parametrize("name", ["minimize", "create_plan", "run_controller"])
def test_stubs_document_the_function_as_help_does(name):
    stub = _stub_functions()[name]
    doc = ast.get_docstring(stub)
    assert doc, f"_slag.pyi: {name} has no docstring"
    runtime = getattr(slag, name).__doc__
    assert _first_paragraph(doc) == _first_paragraph(runtime)


def test_the_examples_type_check_against_the_stubs(tmp_path):
    """A model written as examples/step_edge.py's (plain class attributes)
    is a ``ModelProtocol`` for a type checker, and the examples' calls
    match the stubs' signatures."""
    api = pytest.importorskip("mypy.api")
    examples = pathlib.Path(__file__).resolve().parents[1] / "examples"
    out, err, status = api.run(
        [
            "--ignore-missing-imports",
            "--cache-dir",
            str(tmp_path / "mypy"),
            str(examples / "step_edge.py"),
            str(examples / "hard_trial.py"),
        ]
    )
    assert status == 0, out + err
