"""Type stubs of the compiled core ``slag._slag`` (mirrors the Rust docs)."""

from collections.abc import Callable, Sequence
from os import PathLike
from typing import Any, Literal, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

# The exception classes are defined in Python (``slag._errors``; the three
# bad-input ones are also ``ValueError``s) and re-exported by the core.
from ._errors import BeliefError as BeliefError
from ._errors import ConfigError as ConfigError
from ._errors import DimensionError as DimensionError
from ._errors import ModelError as ModelError
from ._errors import NonFiniteError as NonFiniteError
from ._errors import SimulationError as SimulationError
from ._errors import SlagError as SlagError
from ._errors import SolverError as SolverError
from .models import ModelProtocol

__version__: str

Contingency = Literal["easy", "hard"]
FloatArray = NDArray[np.float64]

class Config:
    """A whole box-trial configuration, validated on construction."""

    def __init__(self, patch: dict[str, Any] | None = None) -> None: ...
    @classmethod
    def from_toml(cls, text: str) -> Config: ...
    @classmethod
    def load(cls, path: str | PathLike[str]) -> Config:
        """A configuration from a TOML file (a patch over the defaults).

        Raises ``ConfigError`` as ``Config(patch)`` does, or for text that is
        not UTF-8; an ``OSError`` (``FileNotFoundError``, ``PermissionError``,
        ..., with ``filename`` set; not a ``SlagError``) if the file cannot
        be read.
        """
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def patched(self, patch: dict[str, Any]) -> Config: ...

Coordinate = Literal["s", "dx", "dy", "dtheta"]

class TrialResult:
    """One box trial: per-update traces as numpy arrays (``N`` = ``len(result)``
    filter updates), plans, summary, true scene and fitted front line."""

    @classmethod
    def from_json(cls, text: str, config: Config | None = None) -> TrialResult: ...
    def to_json(self) -> str: ...
    @property
    def config(self) -> Config | None:
        """The configuration the trial ran with (``None`` if unknown)."""
    @property
    def update(self) -> FloatArray: ...
    @property
    def map_error_m(self) -> FloatArray: ...
    @property
    def goal_probability(self) -> FloatArray: ...
    @property
    def map_estimate(self) -> FloatArray: ...
    @property
    def hypothesis(self) -> FloatArray: ...
    @property
    def tip(self) -> FloatArray: ...
    @property
    def scans(self) -> FloatArray: ...
    @property
    def time_s(self) -> FloatArray:
        """Simulated time of each scan (s), ``(N,)``: 0, then ``control.dt_s`` per update."""
    @property
    def true_target_corner(self) -> FloatArray:
        """The target's true front-left corner (world, m), ``(N, 2)``; NaN if unrecorded."""
    @property
    def true_target_angle(self) -> FloatArray:
        """The target's true angle (rad), ``(N,)``; NaN if unrecorded."""
    @property
    def true_occluder_corner(self) -> FloatArray:
        """The occluder's true front-right corner (world, m), ``(N, 2)``; NaN if unrecorded."""
    @property
    def true_occluder_angle(self) -> FloatArray:
        """The occluder's true angle (rad), ``(N,)``; NaN if unrecorded."""
    @property
    def pushing_occluder(self) -> NDArray[np.bool_]:
        """The paddle pushed the occluder in the step before each scan, ``(N,)`` bool."""
    @property
    def marginals(self) -> dict[Coordinate, FloatArray]:
        """The belief's marginals per update: coordinate -> ``(N, bins)`` probabilities."""
    def marginal_centres(
        self, config: Config | dict[str, Any] | None = None
    ) -> dict[Coordinate, FloatArray]:
        """The marginals' bin centres: coordinate -> ``(bins,)`` (of ``config``, default the trial's)."""
    @property
    def scene(self) -> dict[str, Any]:
        """The true scene: ``target``/``occluder`` (``anchor``, ``corner`` ``(2,)``,
        ``angle_rad``), ``target_size``/``occluder_size``, ``physics``, ``contingency``."""
    @property
    def line(self) -> dict[str, Any]:
        """The fitted front line: ``origin`` ``(2,)`` (world, m), ``angle_rad``."""
    @property
    def plans(self) -> list[dict[str, Any]]: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...

def run_trial(
    config: Config | dict[str, Any] | None = None,
    seed: int = 0,
    *,
    contingency: Contingency = "easy",
) -> TrialResult: ...
def run_experiment(
    config: Config | dict[str, Any] | None = None,
    *,
    out: str | PathLike[str],
    trials: int = 12,
    first_seed: int = 0,
    contingencies: Sequence[Contingency] = ("easy", "hard"),
    jobs: int = 1,
    progress: Callable[[dict[str, Any], bool], object] | None = None,
) -> dict[str, Any]: ...
def default_config_toml() -> str: ...
def default_settings(
    kind: Literal["controller", "planner", "sqp", "particle_filter", "histogram_filter"],
) -> dict[str, Any]:
    """Every key of a group of settings with its default value, as a dict:
    ``"controller"`` (``run_controller(settings=...)``, with its ``planner``
    group inside), ``"planner"`` (``create_plan(settings=...)``), ``"sqp"``
    (``minimize(settings=...)``, ``solve_dirtran(sqp=...)``),
    ``"particle_filter"`` and ``"histogram_filter"`` (``filter=...`` with a
    particle or histogram belief). A settings dict may give any subset of
    these keys; docs/settings.md says what each one means.

    Raises ``ConfigError`` for another ``kind``.
    """

class SqpResult:
    x: FloatArray
    objective: float
    constraint_violation: float
    status: Literal[
        "converged", "infeasible", "iteration_limit", "stalled", "qp_failure", "interrupted"
    ]
    message: str
    converged: bool
    iterations: int
    qp_solves: int
    unevaluated_trials: int
    """Trial points where a callback returned NaN or infinity (each a
    rejected step): many in a ``"stalled"`` solve say the problem is not
    finite near the solver's path."""
    equality_multipliers: FloatArray
    """``λ`` of ``equalities(x) = 0``, from the last QP, with the convention
    ``∇f + Jᵀλ + Gᵀν = 0`` at a solution away from the bounds."""
    inequality_multipliers: FloatArray
    """``ν ≥ 0`` of ``inequalities(x) <= 0``, from the last QP."""

Matrix = ArrayLike | tuple[ArrayLike, ArrayLike, ArrayLike] | Any
VectorFn = Callable[[FloatArray], ArrayLike]
MatrixFn = Callable[[FloatArray], Matrix]

def minimize(
    objective: Callable[[FloatArray], float],
    x0: ArrayLike,
    *,
    gradient: VectorFn | None = None,
    equalities: tuple[VectorFn, MatrixFn] | None = None,
    inequalities: tuple[VectorFn, MatrixFn] | None = None,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    hessian: MatrixFn | None = None,
    settings: dict[str, Any] | None = None,
    callback: Callable[[dict[str, Any]], bool | None] | None = None,
) -> SqpResult:
    """Minimises ``objective(x)`` subject to ``equalities(x) = 0``,
    ``inequalities(x) <= 0`` and ``lower <= x <= upper`` by slag's SQP solver
    (ℓ1 penalty, trust region, Clarabel QPs). The GIL is released between
    callbacks.

    ``gradient`` defaults to central finite differences, ``hessian`` to
    quasi-Newton; ``equalities``/``inequalities`` are ``(function, jacobian)``
    pairs (Jacobians dense, ``(rows, cols, values)`` triplets or scipy
    sparse); ``settings`` holds ``SqpSettings`` fields. ``callback(dict)``
    is called after each iteration with its statistics (``iteration``,
    ``merit``, ``objective``, ``violation``, ``penalty``, ``trust_radius``,
    ``step_norm``, ``ratio``, ``accepted``, ``second_order_correction``); a
    truthy return stops the solve with status ``"interrupted"`` at the last
    accepted point, an exception stops it and is raised.

    Raises ``ConfigError`` for bad settings or bounds, ``DimensionError`` for
    a callback output of the wrong shape, ``NonFiniteError`` for NaN in
    ``x0`` or at an accepted point; a callback's own exception as itself.
    """

class StepEdgeModel:
    """slag-core's step-edge domain, in Rust."""

    def __init__(self) -> None: ...

class HistogramBelief:
    def __init__(
        self,
        lower: ArrayLike,
        upper: ArrayLike,
        bins: Sequence[int],
        *,
        probabilities: ArrayLike | None = None,
        log_density: Callable[[FloatArray], ArrayLike] | None = None,
    ) -> None: ...
    @property
    def probabilities(self) -> FloatArray: ...
    @property
    def log_probabilities(self) -> FloatArray: ...
    @property
    def centres(self) -> FloatArray: ...
    @property
    def lower(self) -> FloatArray: ...
    @property
    def upper(self) -> FloatArray: ...
    @property
    def bins(self) -> list[int]: ...
    def mode(self) -> FloatArray: ...
    def mean(self) -> FloatArray: ...
    def covariance(self) -> FloatArray: ...
    @property
    def edge_mass(self) -> float:
        """The probability in the grid's boundary cells (first or last bin
        along some axis): near 1 when the measurements point outside the
        grid (the truth is not in it)."""
        ...
    def kl_divergence(self, other: HistogramBelief) -> float: ...
    def ball_probability(self, centre: ArrayLike, radius: float) -> float:
        """The probability within Euclidean distance ``radius`` of ``centre``.

        Raises ``ConfigError`` if ``radius`` is negative or not finite,
        ``NonFiniteError`` if ``centre`` holds NaN or infinity.
        """

class ParticleBelief:
    def __init__(
        self, particles: ArrayLike, *, seed: int = 0, log_weights: ArrayLike | None = None
    ) -> None: ...
    @property
    def particles(self) -> FloatArray: ...
    @property
    def weights(self) -> FloatArray: ...
    @property
    def effective_sample_size(self) -> float: ...
    def mode(self) -> FloatArray: ...
    def mean(self) -> FloatArray: ...
    def covariance(self) -> FloatArray: ...
    def ball_probability(self, centre: ArrayLike, radius: float) -> float:
        """The probability within Euclidean distance ``radius`` of ``centre``.

        Raises ``ConfigError`` if ``radius`` is negative or not finite,
        ``NonFiniteError`` if ``centre`` holds NaN or infinity.
        """
    def __len__(self) -> int: ...

Model = StepEdgeModel | ModelProtocol
Belief = HistogramBelief | ParticleBelief

class DerivativeCheck(TypedDict):
    name: str
    max_error: float
    entry: tuple[int, ...]
    analytic: float
    finite_difference: float
    passed: bool

def check_derivatives(
    model: Model, x: ArrayLike, u: ArrayLike, *, tolerance: float = 1e-6
) -> list[DerivativeCheck]:
    """Compares each derivative the model supplies with finite differences
    at the state ``x`` (``n``) and action ``u`` (``m``), before planning
    with it: a wrong Jacobian does not fail loudly, the SQP just plans
    badly.

    One dict per supplied derivative, in the order ``dynamics_jacobians A``,
    ``dynamics_jacobians B``, ``observation_jacobian``,
    ``observation_jacobian_derivatives``, ``goal_jacobian``: ``max_error``
    is the largest ``|a - d| / (1 + |d|)`` over the entries (``a`` the
    model's value, ``d`` a Richardson-extrapolated central difference with
    step ``1e-4 * max(1, |x_j|)``), ``entry`` the worst entry's index
    (``(row, column)``, or ``(j, row, column)`` for ``∂H/∂x_j``),
    ``analytic`` and ``finite_difference`` its two values, ``passed``
    whether ``max_error <= tolerance``. Derivatives the model leaves out are
    finite differences already and are not listed (``[]`` if it supplies
    none). ``observation_jacobian_derivatives`` is compared with
    differences of ``observation_jacobian``, so a wrong ``H`` shows in both.
    Features narrower than ~1 % of the state's scale need the state
    rescaled, not the tolerance raised.

    Raises ``ConfigError`` for a negative or non-finite ``tolerance``,
    ``DimensionError`` if ``x`` or ``u`` has the wrong length or a
    derivative the wrong shape, ``NonFiniteError`` for NaN in ``x``, ``u``
    or a model output; an exception in the model's own code as itself.
    """

def solve_dirtran(
    model: Model,
    samples: ArrayLike,
    *,
    horizon: int = 20,
    action_cost: float = 0.5,
    goal: bool = True,
    initial_actions: ArrayLike | None = None,
    transcription: Literal["shooting", "direct"] = "shooting",
    sqp: dict[str, Any] | None = None,
    region_scale: ArrayLike | None = None,
) -> dict[str, Any]:
    """Solves one DirTran (Problem 1 of the paper) from ``samples`` (whole states
    ``(k, n)``, row 0 the hypothesis; every row with the same known part).

    Returns ``actions`` ``(T-1, m)``, ``states`` ``(k, T, n)``,
    ``log_weights`` ``(k, T)``, ``confusion`` ``(T,)``, ``cost``,
    ``goal_error`` (``‖g(x)‖∞`` of the hypothesis's rolled-out final state
    when ``goal``, else 0: an information plan has no goal to miss),
    ``status``, ``converged`` and ``iterations``. Ctrl-C raises
    ``KeyboardInterrupt`` (checked after each SQP iteration).
    """
def create_plan(
    model: Model,
    belief: Belief,
    known: ArrayLike,
    *,
    settings: dict[str, Any] | None = None,
    seed: int = 0,
    goal_radius: float = 0.01,
    goal_probability: float = 0.5,
    static_world: bool = True,
    filter: dict[str, Any] | None = None,
    outliers: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """``CreatePlan`` (Algorithm 2): draws the hypothesis (the belief's mode)
    and ``k - 1`` samples with a ``ChaCha8(seed)`` stream, solves the
    goal-directed DirTran and, if its nominal final belief is not confident
    and ``information_plans`` is on, an information-gathering one (GIL
    released).

    ``settings`` is a dict of planner settings (any subset of
    ``default_settings("planner")``'s keys; docs/settings.md says what each
    means). ``goal_radius`` (finite, ``> 0``) and ``goal_probability``
    (``0 < ω ≤ 1``) are ``r`` and ``ω`` of ``Θ``; ``seed`` is a non-negative
    integer. Returns the chosen solve (as ``solve_dirtran``) plus
    ``samples``, ``hypothesis``, ``solves``, ``nominal_goal_probability``.
    ``outliers = (weight, density)`` makes the filter's likelihood
    ``(1 - weight) N(z; h(x), Q) + weight * density``: one wild reading then
    cannot move the belief far.

    Raises ``ConfigError`` for a bad setting, ``goal_radius``,
    ``goal_probability`` or ``seed``; ``DimensionError`` if ``known`` or the
    belief does not fit the model; ``SolverError`` if no plan could be made;
    ``KeyboardInterrupt`` on Ctrl-C (checked after each SQP iteration: a
    long horizon can take minutes).
    """
def run_controller(
    model: Model,
    belief: Belief,
    world: Any,
    *,
    settings: dict[str, Any] | None = None,
    seed: int = 0,
    static_world: bool = True,
    filter: dict[str, Any] | None = None,
    on_update: Callable[[dict[str, Any]], bool | None] | None = None,
    outliers: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Runs the re-planning controller (Algorithm 1) until ``Θ ≥ ω`` or a
    limit: plan, execute in ``world``, filter each measurement, re-plan when
    the belief diverges (GIL released between callbacks).

    ``world`` has ``known_state()`` and ``execute(u)`` returning
    ``(known, z)`` or a list of such pairs; ``settings`` holds controller
    settings (any subset of ``default_settings("controller")``'s keys:
    ``goal_radius``, ``goal_probability``, ``max_updates``, ``planner``, ...;
    docs/settings.md says what each means, and that a goal beyond one
    plan's reach needs ``planner.fallback_goal_distance``); ``seed`` (a non-negative integer)
    seeds the planner's sampling. ``on_update(dict)`` is called after each
    filter update (``update``, ``known``, ``z``, ``action``, ``theta``,
    ``mode``, ``plan``, ``step``, and ``belief``, a copy of the belief
    after the update); a truthy return stops the run (termination
    ``"stopped"``), an exception stops it and is raised from here.
    ``outliers`` as for ``create_plan``.

    Returns ``termination``, ``updates``, ``goal_probability``,
    ``goal_solves_failed`` (plans whose goal-directed solve failed: most of
    them in a ``"plan_limit"`` run say the goal is out of one plan's reach or
    a model is not smooth along the way), ``last_goal_status`` (the last
    one's SQP status, or ``None``), ``belief`` (the final one), ``plans`` and
    per-update arrays ``known``, ``z``,
    ``action``, ``theta``, ``mode``, ``plan``, ``step``.

    Raises ``ConfigError`` for a bad setting or ``seed``, ``DimensionError``
    if the belief does not fit the model, ``SolverError`` if no plan could
    be made; a model's, ``world``'s or ``on_update``'s exception as itself;
    ``KeyboardInterrupt`` on Ctrl-C, also while a plan is being made (it is
    abandoned: planning a long horizon can take minutes).
    """
