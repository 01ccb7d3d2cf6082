"""slag: belief-space planning for robots that act to see.

The box scenario (SLAG, simultaneous localisation and grasping)::

    import slag
    config = slag.Config({"planner": {"action_repeat": 5}})
    result = slag.run_trial(config, seed=0, contingency="hard")
    result.map_error_m          # numpy, one entry per filter update
    result.summary["success"]

The planner on your own problem: write a model in Python (see
``slag.StepEdgeModel`` for the Rust reference and ``examples/`` for the same
domain in Python), check the derivatives it supplies with
``slag.check_derivatives``, then ``slag.solve_dirtran``, ``slag.create_plan``
or ``slag.run_controller``. The SQP solver on its own: ``slag.minimize``.

Errors: slag's own are ``slag.SlagError`` subclasses (``ConfigError``,
``DimensionError``, ``NonFiniteError``, ``ModelError``, ``BeliefError``,
``SolverError``, ``SimulationError``); the bad-input ones, ``ConfigError``,
``DimensionError`` and ``NonFiniteError``, are also ``ValueError`` s, so
``except ValueError`` catches bad input as with numpy and scipy. Otherwise
Python's conventions hold: an exception raised in one of your callbacks
reaches you as itself; an argument of the wrong type (a dtype that is not
real, a float where an integer is needed) is a ``TypeError``; a file that
cannot be read (``Config.load``) is an ``OSError`` such as
``FileNotFoundError``.
"""

from ._errors import (
    BeliefError,
    ConfigError,
    DimensionError,
    ModelError,
    NonFiniteError,
    SimulationError,
    SlagError,
    SolverError,
)
from ._slag import (
    Config,
    HistogramBelief,
    ParticleBelief,
    SqpResult,
    StepEdgeModel,
    TrialResult,
    __version__,
    check_derivatives,
    create_plan,
    default_config_toml,
    default_settings,
    minimize,
    run_controller,
    run_experiment,
    run_trial,
    solve_dirtran,
)
from .models import ModelProtocol

__all__ = [
    "BeliefError",
    "Config",
    "ConfigError",
    "DimensionError",
    "HistogramBelief",
    "ModelError",
    "ModelProtocol",
    "NonFiniteError",
    "ParticleBelief",
    "SimulationError",
    "SlagError",
    "SolverError",
    "SqpResult",
    "StepEdgeModel",
    "TrialResult",
    "__version__",
    "check_derivatives",
    "create_plan",
    "default_config_toml",
    "default_settings",
    "minimize",
    "run_controller",
    "run_experiment",
    "run_trial",
    "solve_dirtran",
]
