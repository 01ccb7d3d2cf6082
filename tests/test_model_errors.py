"""Bad user models and inputs raise typed exceptions; a callback's own
exception comes back as itself; nothing panics."""

import warnings

import numpy as np
import pytest

import slag
from step_edge import START, StepEdge, StepEdgeWorld, histogram_prior

SAMPLES = np.array([[START, 0.1], [START, -0.1]])


class Boom(Exception):
    pass


class RaisingObservation(StepEdge):
    def observe(self, x):
        raise Boom("observe failed")


class NanDynamics(StepEdge):
    def step(self, x, u):
        return np.array([np.nan, x[1]])


class WrongShape(StepEdge):
    def observe(self, x):
        return np.array([0.5, 0.5])


class WrongJacobianShape(StepEdge):
    def observation_jacobian(self, x):
        return np.zeros((2, 2))


class StringOutput(StepEdge):
    def goal(self, x):
        return np.array(["a"])


def test_callback_exception_propagates_as_itself():
    with pytest.raises(Boom, match="observe failed"):
        slag.solve_dirtran(RaisingObservation(), SAMPLES, horizon=5)


def test_callback_exception_in_the_controller_and_world():
    class BadWorld(StepEdgeWorld):
        def execute(self, u):
            raise Boom("world failed")

    with pytest.raises(Boom, match="world failed"):
        slag.run_controller(StepEdge(), histogram_prior(), BadWorld(0.1))
    with pytest.raises(Boom):
        slag.run_controller(RaisingObservation(), histogram_prior(), StepEdgeWorld(0.1))


def test_nan_from_a_model_is_a_typed_error():
    with pytest.raises(slag.NonFiniteError, match="dynamics"):
        slag.solve_dirtran(NanDynamics(), SAMPLES, horizon=5)


def test_wrong_output_shapes_raise_dimension_error():
    with pytest.raises(slag.DimensionError, match="observation"):
        slag.solve_dirtran(WrongShape(), SAMPLES, horizon=5)
    with pytest.raises(slag.DimensionError, match="observation_jacobian"):
        slag.solve_dirtran(WrongJacobianShape(), SAMPLES, horizon=5)
    with pytest.raises(TypeError, match="goal"):
        slag.solve_dirtran(StringOutput(), SAMPLES, horizon=5)


def test_wrong_input_shapes_and_dtypes_raise():
    with pytest.raises(slag.DimensionError, match="samples"):
        slag.solve_dirtran(StepEdge(), np.zeros((2, 3)))
    with pytest.raises(slag.DimensionError, match="known"):
        slag.create_plan(StepEdge(), histogram_prior(), [0.0, 1.0])
    with pytest.raises(TypeError):
        slag.solve_dirtran(StepEdge(), SAMPLES.astype(complex))
    with pytest.raises(slag.DimensionError, match="probabilities"):
        slag.HistogramBelief([0.0], [1.0], [10], probabilities=np.ones(9))
    with pytest.raises(slag.DimensionError, match="particles"):
        slag.ParticleBelief(np.ones(5))
    with pytest.raises(TypeError, match="belief"):
        slag.create_plan(StepEdge(), "not a belief", [START])


def test_belief_of_the_wrong_dimension():
    belief = slag.HistogramBelief([0.0, 0.0], [1.0, 1.0], [4, 4])
    assert belief.probabilities.shape == (4, 4)
    with pytest.raises(slag.DimensionError, match="uncertain"):
        slag.create_plan(StepEdge(), belief, [START])


def test_bad_model_definitions_and_settings_raise_config_error():
    class NoNoise:
        known_dim = uncertain_dim = action_dim = observation_dim = goal_dim = 1

    with pytest.raises(slag.ConfigError, match="noise_covariance"):
        slag.solve_dirtran(NoNoise(), SAMPLES)

    class NotPositive(StepEdge):
        noise_covariance = np.array([[-1.0]])

    with pytest.raises(slag.ConfigError, match="noise_covariance"):
        slag.solve_dirtran(NotPositive(), SAMPLES)
    with pytest.raises(slag.ConfigError, match="horizon"):
        slag.create_plan(StepEdge(), histogram_prior(), [START], settings={"horizon": 1})
    # A horizon no allocation can hold is refused before anything is built.
    with pytest.raises(slag.ConfigError, match="horizon"):
        slag.solve_dirtran(StepEdge(), SAMPLES, horizon=10**12)
    with pytest.raises(slag.ConfigError, match="horizonn"):
        slag.create_plan(StepEdge(), histogram_prior(), [START], settings={"horizonn": 5})
    with pytest.raises(slag.ConfigError, match="transcription"):
        slag.solve_dirtran(StepEdge(), SAMPLES, transcription="magic")
    with pytest.raises(slag.ConfigError, match="grid"):
        slag.HistogramBelief([1.0], [0.0], [10])


def test_degenerate_belief_raises_belief_error():
    with pytest.raises(slag.BeliefError):
        slag.HistogramBelief([0.0], [1.0], [3], probabilities=np.zeros(3))


@pytest.mark.parametrize(
    "field, value",
    [
        ("uncertain_dim", 0),
        ("action_dim", 0),
        ("observation_dim", 0),
        ("goal_dim", 0),
        ("known_dim", -1),
        ("action_dim", 2**62),
    ],
)
def test_an_empty_or_huge_model_dimension_names_the_field(field, value):
    # Zero-sized actions or states made the bindings split arrays into
    # empty rows (a Rust panic, which Python's `except Exception` does not
    # catch); a huge one overflowed an allocation.
    model = type("Broken", (StepEdge,), {field: value})()
    with pytest.raises(slag.ConfigError, match=f"model.{field}"):
        slag.solve_dirtran(model, SAMPLES, horizon=5)


def test_a_model_with_no_known_part_is_accepted():
    # known_dim = 0 is a valid layout (the whole state uncertain); with the
    # step edge's two-component arrays it then fails on the shapes, as a
    # dimension error, not on the declaration.
    model = type("AllUncertain", (StepEdge,), {"known_dim": 0})()
    with pytest.raises(slag.DimensionError):
        slag.solve_dirtran(model, SAMPLES, horizon=5)


def test_a_non_finite_solver_setting_names_it():
    # Settings dicts are read through JSON, which has no NaN: the value is
    # named rather than read as a missing (null) one.
    with pytest.raises(slag.ConfigError, match="max_trust_radius.*not a finite number"):
        slag.solve_dirtran(StepEdge(), SAMPLES, horizon=5, sqp={"max_trust_radius": float("nan")})


PROTOCOL_MEMBERS = [
    "known_dim",
    "uncertain_dim",
    "action_dim",
    "observation_dim",
    "goal_dim",
    "noise_covariance",
    "step",
    "observe",
    "goal",
]


def test_the_model_protocol_names_what_the_bindings_require():
    # The protocol's members, as written in slag/models.py.
    declared = set(slag.ModelProtocol.__annotations__) | {
        n for n in vars(slag.ModelProtocol) if not n.startswith("_")
    }
    assert declared == set(PROTOCOL_MEMBERS)
    # A model of exactly those members plans (derivatives by finite
    # differences); without any one of them, the error names it.
    def model(without=None):
        members = {n: getattr(StepEdge, n) for n in PROTOCOL_MEMBERS if n != without}
        return type("Minimal", (), members)()

    slag.solve_dirtran(model(), SAMPLES, horizon=5)
    for name in PROTOCOL_MEMBERS:
        with pytest.raises(slag.ConfigError, match=name):
            slag.solve_dirtran(model(without=name), SAMPLES, horizon=5)


class Float32Observation(StepEdge):
    observation_jacobian = None  # type: ignore[assignment]

    def observe(self, x):
        return super().observe(x).astype(np.float32)


def test_float32_model_outputs_warn_and_float64_ones_do_not():
    with pytest.warns(RuntimeWarning, match=r"model\.observe\(x\) returned float32 values"):
        slag.solve_dirtran(Float32Observation(), SAMPLES, horizon=3)
    with pytest.warns(RuntimeWarning, match=r"objective f\(x\) returned float32"):
        slag.minimize(lambda x: np.float32(x[0] ** 2), [1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slag.solve_dirtran(StepEdge(), SAMPLES, horizon=3)
        slag.minimize(lambda x: x[0] ** 2, [1.0])
        slag.minimize(lambda x: np.array([x[0] ** 2]), [1.0])
    # Under `-W error` the warning is the error.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RuntimeWarning, match="float32"):
            slag.solve_dirtran(Float32Observation(), SAMPLES, horizon=3)
