"""Shared fixtures: the examples directory on the path, and a short trial
configuration (few filter updates) so the scenario tests stay quick."""

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "examples"))

SHORT_TRIAL_TOML = """
[planner.controller]
max_updates = 30
"""


@pytest.fixture
def short_config_file(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(SHORT_TRIAL_TOML)
    return path
