"""The exception classes of slag (raised by the compiled core, which imports
them from here).

::

    SlagError
    ├── ConfigError        (also a ValueError) a setting or argument out of range,
    │                      a config that does not parse
    ├── DimensionError     (also a ValueError) an array or model output of the
    │                      wrong length or shape
    ├── NonFiniteError     (also a ValueError) NaN or infinity from a model or
    │                      in an input
    ├── ModelError         a user model failed (not by a Python exception)
    ├── BeliefError        a belief with no mass left
    ├── SolverError        the QP solver broke down, a plan could not be made
    └── SimulationError    the box world: no admissible scene, physics, file I/O

The three bad-input classes are also ``ValueError`` s, so ``except
ValueError`` catches bad input as it does with numpy and scipy.
"""

__all__ = [
    "BeliefError",
    "ConfigError",
    "DimensionError",
    "ModelError",
    "NonFiniteError",
    "SimulationError",
    "SlagError",
    "SolverError",
]


class SlagError(Exception):
    """The base of every error slag raises."""


class ConfigError(SlagError, ValueError):
    """A setting or argument is out of range, or a configuration does not parse."""


class DimensionError(SlagError, ValueError):
    """An array or model output has the wrong length or shape."""


class NonFiniteError(SlagError, ValueError):
    """NaN or infinity where a finite number is needed (model outputs, inputs)."""


class ModelError(SlagError):
    """A user model failed other than by raising a Python exception."""


class BeliefError(SlagError):
    """A belief is degenerate (no probability mass left)."""


class SolverError(SlagError):
    """The QP solver broke down, or planning could not produce a plan."""


class SimulationError(SlagError):
    """The box world failed: no admissible scene, physics, file I/O."""


# Shown (and pickled) as ``slag.ConfigError`` etc., where users find them.
for _cls in (
    SlagError,
    ConfigError,
    DimensionError,
    NonFiniteError,
    ModelError,
    BeliefError,
    SolverError,
    SimulationError,
):
    _cls.__module__ = "slag"
del _cls
