"""The interface of a model written in Python, for type checkers and
readers: any object with these attributes and methods can be passed where
``slag`` takes a model (``slag.StepEdgeModel`` is the Rust one)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ModelProtocol"]


class ModelProtocol(Protocol):
    """What a model written in Python provides (``examples/step_edge.py``
    is one).

    Required: the five dimensions, ``noise_covariance``, ``step``,
    ``observe`` and ``goal``. The state ``x`` is the known part (the
    robot's own configuration, ``known_dim`` components) followed by the
    uncertain part (``uncertain_dim``), as one array of ``n`` components.
    Dimensions are ints of at least 1, but ``known_dim``, which may be 0;
    anything else is a ``ConfigError`` naming ``model.<field>``. Optional,
    with finite differences when absent or ``None``: ``action_bounds =
    (lower, upper)``, ``dynamics_jacobians(x, u) -> (A (n, n), B (n, m))``,
    ``observation_jacobian(x) -> (p, n)``,
    ``observation_jacobian_derivatives(x) -> (n, p, n)`` and
    ``goal_jacobian(x) -> (d, n)``. ``slag.check_derivatives(model, x, u)``
    compares those a model supplies with finite differences.
    """

    # Read-only members (properties here), so that a model may define them
    # as plain class attributes of narrower types (``known_dim = 1``,
    # ``noise_covariance = np.array(...)``) and still type-check.
    @property
    def known_dim(self) -> int: ...
    @property
    def uncertain_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def observation_dim(self) -> int: ...
    @property
    def goal_dim(self) -> int: ...
    @property
    def noise_covariance(self) -> ArrayLike | Callable[[], ArrayLike]:  # (p, p)
        """``Q``, the observation noise's covariance, or a method returning it."""
        ...

    def step(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> ArrayLike: ...  # (n,)
    def observe(self, x: NDArray[np.float64]) -> ArrayLike: ...  # (p,)
    def goal(self, x: NDArray[np.float64]) -> ArrayLike: ...  # (d,)
