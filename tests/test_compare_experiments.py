"""scripts/compare_experiments.py against hand-made experiment directories."""

import importlib.util
import json
import pathlib
import subprocess
import sys

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "compare_experiments.py"


def load_script():
    spec = importlib.util.spec_from_file_location("compare_experiments", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write(directory: pathlib.Path, outcomes: dict[int, tuple[bool, float, int]]) -> pathlib.Path:
    """A summary.json of hard trials: seed -> (success, final error, updates)."""
    directory.mkdir()
    trials = [
        {"seed": s, "success": ok, "final_error_m": err, "filter_updates": n}
        for s, (ok, err, n) in outcomes.items()
    ]
    summary = {"config": {}, "contingencies": {"hard": {"trials": trials}}, "paper_claims": []}
    (directory / "summary.json").write_text(json.dumps(summary))
    return directory


def test_sign_test_is_the_exact_binomial():
    sign_test = load_script().sign_test
    assert sign_test(0, 10) == 2 / 1024
    assert sign_test(3, 3) == 1.0
    # P(X <= 2) for n = 9: (1 + 9 + 36) / 512, doubled.
    assert abs(sign_test(7, 2) - 2 * 46 / 512) < 1e-15
    assert sign_test(0, 0) == 1.0


def test_compares_on_the_shared_seeds(tmp_path):
    base = write(tmp_path / "a", {0: (True, 0.01, 100), 1: (False, 0.12, 300), 2: (True, 0.005, 200), 3: (False, 0.05, 50)})
    other = write(tmp_path / "b", {1: (True, 0.01, 150), 2: (False, 0.2, 250), 3: (True, 0.01, 90), 9: (True, 0.0, 1)})
    out = subprocess.run([sys.executable, SCRIPT, base, other], capture_output=True, text=True, check=True)
    # Seeds 1-3: other 2 / 3 against 1 / 3 (won 1 and 3, lost 2); one
    # failure of 10 cm or more each (base seed 1, other seed 2); medians of
    # 150, 250, 90 and 300, 200, 50.
    header, result = out.stdout.strip().split("\n")
    assert header == f"{other} (first) against {base} (second); won and lost are {other}'s:"
    assert result == (
        "hard seeds 1-3 (3): 2 / 3 against 1 / 3; won 2, lost 1 (sign test p = 1.000); "
        "failures >= 10 cm 1 against 1; median updates 150 against 200"
    )


def test_directories_without_a_shared_seed_are_an_error(tmp_path):
    base = write(tmp_path / "a", {0: (True, 0.01, 100)})
    other = write(tmp_path / "b", {1: (True, 0.01, 100)})
    out = subprocess.run([sys.executable, SCRIPT, base, other], capture_output=True, text=True)
    assert out.returncode == 2 and "share no seed" in out.stderr
    missing = subprocess.run([sys.executable, SCRIPT, base, tmp_path / "nowhere"], capture_output=True, text=True)
    assert missing.returncode == 2 and "cannot read" in missing.stderr
