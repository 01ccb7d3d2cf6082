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

    Dimensions are ints of at least 1, but ``known_dim``, which may be 0;
    anything else is a ``ConfigError`` naming ``model.<field>``. Optional,
    with finite differences when absent or ``None``: ``action_bounds =
    (lower, upper)``, ``dynamics_jacobians(x, u) -> (A (n, n), B (n, m))``,
    ``observation_jacobian(x) -> (p, n)``,
    ``observation_jacobian_derivatives(x) -> (n, p, n)`` and
    ``goal_jacobian(x) -> (d, n)``.
    """

    known_dim: int
    uncertain_dim: int
    action_dim: int
    observation_dim: int
    goal_dim: int
    noise_covariance: ArrayLike | Callable[[], ArrayLike]  # (p, p)

    def step(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> ArrayLike: ...  # (n,)
    def observe(self, x: NDArray[np.float64]) -> ArrayLike: ...  # (p,)
    def goal(self, x: NDArray[np.float64]) -> ArrayLike: ...  # (d,)
