"""Tests of the input checks of issue 21: states, angles, magnitudes, complex, gains, "never".

Each check is tested against a value built by another route: an angle wrapped
with ``atan2``, a gain whose smallest eigenvalue is known by construction, a
state's quantities against the arm's own methods, step measures against the
definition "no NaN, inf for never".
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof import Arm, ArmParams, RobotState, TaskState, validation, wrap_angle
from planar3dof.analysis import decay_time, detection_delay, rise_time, settling_time, step_info
from planar3dof.control import (
    DampedJointPD,
    IKController,
    JointPD,
    Switched,
    gravity_compensation,
    pd_equilibrium,
    switch_times,
)
from planar3dof.trajectory import minimum_jerk
from strategies import random_arm, random_spd, regular_angles

# -- RobotState: a validating constructor, a trusted path ----------------------------------


@pytest.mark.parametrize(("arguments", "message"), [
    ({"q": [0.1, np.nan, 0.2]}, "q must be finite"),
    ({"q": [0.1, np.inf, 0.2]}, "q must be finite"),
    ({"q": None}, "q must"),
    ({"q": [0.1, 0.2]}, r"q must have shape \(3,\) or \(\.\.\., 3\)"),
    ({"q": [0.1, 0.2, 0.3, 0.4]}, r"q must have shape \(3,\) or \(\.\.\., 3\)"),
    ({"q": [0.1, 0.2j, 0.3]}, "q must be joint angles in rad"),
    ({"q": ["0.1", "0.2", "0.3"]}, "q must be joint angles in rad"),
    ({"q": "abc"}, "q must be joint angles in rad"),
    ({"q": [0.1, 1e300, 0.2]}, "q must be at most 1e[+]100 in magnitude"),
    ({"dq": [0.1, np.nan, 0.2]}, "dq must be finite"),
    ({"dq": [1j, 0.0, 0.0]}, "dq must be joint velocities in rad/s"),
    ({"q": np.zeros((2, 3)), "dq": np.zeros((4, 3))}, "q and dq must have the same shape"),
    ({"t": np.nan}, "t must be finite"),
    ({"t": 1j}, "t must be a number in s"),
    ({"t": np.complex128(1.0)}, "t must be a number in s"),
    ({"t": "0.5"}, "t must be a number in s"),
    ({"t": None}, "t must be a number in s"),
    ({"arm": None}, "arm must be a planar3dof.Arm"),
    ({"arm": ArmParams()}, "arm must be a planar3dof.Arm"),
    ({"signals": [1.0, 2.0]}, "signals must be a mapping"),
])
def test_robot_state_refuses_bad_input_by_name(arguments, message):
    good = {"arm": Arm(), "q": [0.3, -0.2, 0.1], "dq": [0.1, 0.0, -0.2], "t": 0.5}
    with pytest.raises(ValueError, match=message):
        RobotState(**(good | arguments))


def test_robot_state_copies_its_inputs_and_takes_batches_and_one_velocity():
    rng = np.random.default_rng(210)
    arm = random_arm(rng)
    q, dq = regular_angles(rng), rng.uniform(-2.0, 2.0, 3)
    state = RobotState(arm, q, dq, float(rng.uniform(0.0, 5.0)), {"r": np.ones(3)})
    q[0] += 1.0  # the caller's array changes; the state's does not
    assert state.q[0] == pytest.approx(q[0] - 1.0)
    batch = rng.uniform(-2.0, 2.0, (4, 3))
    many = RobotState(arm, batch, dq)  # one velocity for every configuration broadcasts
    for k in range(4):
        np.testing.assert_allclose(many.dx[k], arm.jacobian(batch[k]) @ dq, rtol=1e-13)


def test_the_trusted_path_gives_the_same_state_without_copies():
    rng = np.random.default_rng(211)
    arm = random_arm(rng)
    q, dq = regular_angles(rng), rng.uniform(-2.0, 2.0, 3)
    signals = {"r": rng.normal(size=3)}
    checked = RobotState(arm, q, dq, 0.7, signals)
    trusted = RobotState._trusted(arm, q, dq, 0.7, signals)
    assert trusted.q is q and trusted.dq is dq and trusted.signals is signals
    for name in ("x", "dx", "J", "dJ", "M", "C", "g"):
        np.testing.assert_array_equal(getattr(trusted, name), getattr(checked, name), name)
    # the quantities are the model's, evaluated by its methods
    np.testing.assert_allclose(trusted.M, arm.mass_matrix(q), rtol=1e-15)
    np.testing.assert_allclose(trusted.position.Lambda, checked.position.Lambda, rtol=1e-12)
    assert RobotState._trusted(arm, q, dq, 0.0).signals == {}


def test_task_state_refuses_what_is_not_a_state_and_reads_no_quantity_to_check_one():
    with pytest.raises(ValueError, match="state must be a planar3dof.RobotState, got NoneType"):
        TaskState(None, "pose")
    with pytest.raises(ValueError, match="state must be a planar3dof.RobotState, got Arm"):
        TaskState(Arm(), "pose")
    state = RobotState(random_arm(5), [0.2, 0.9, -0.4], [0.1, 0.2, 0.3])
    TaskState(state, "position")
    assert "J" not in vars(state) and "M" not in vars(state)  # the check computed nothing


def test_check_arm_remembers_a_class_only_with_its_parameters():
    class Half:  # built like an arm, but without the model's methods
        params = ArmParams()

    validation.check_arm(Arm())
    validation.check_arm(Arm(ArmParams(l=(0.7, 0.4, 0.3))))
    with pytest.raises(ValueError, match="arm must be a planar3dof.Arm, got Half"):
        validation.check_arm(Half())
    broken = Arm()
    broken.params = None  # an Arm whose parameters were replaced is checked again
    with pytest.raises(ValueError, match="model must be a planar3dof.Arm"):
        validation.check_arm(broken, "model")


# -- angles ----------------------------------------------------------------------------------


@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=7))
def test_wrap_angle_matches_atan2_of_sine_and_cosine(angles):
    a = np.array(angles)
    wrapped = wrap_angle(a)
    assert ((wrapped > -math.pi) & (wrapped <= math.pi)).all()
    other = np.arctan2(np.sin(a), np.cos(a))  # in [-pi, pi]: -pi is the same angle as pi
    difference = np.abs(np.angle(np.exp(1j * (wrapped - other))))
    assert (difference < 1e-9 * np.maximum(1.0, np.abs(a))).all()


@pytest.mark.parametrize(("angle", "message"), [
    (None, "angle must be finite"),
    (np.nan, "angle must be finite"),
    (np.inf, "angle must be finite"),
    ([0.1, -np.inf], "angle must be finite"),
    (1j, "angle must be angles in rad"),
    ("pi", "angle must be angles in rad"),
    (1e300, "angle must be at most 1e[+]100 in magnitude"),
])
def test_wrap_angle_refuses_what_is_no_angle(angle, message):
    with pytest.raises(ValueError, match=message):
        wrap_angle(angle)


# -- real numbers: no text, no complex, no absurd magnitude ------------------------------------


@pytest.mark.parametrize("value", [1j, np.complex128(2.0), np.array(1.0 + 2.0j), "2.5",
                                   np.str_("2.5"), b"2.5", True, np.bool_(True), None])
def test_a_number_is_not_text_complex_or_a_flag(value):
    with pytest.raises(ValueError, match="x must be a number"):
        validation.finite_number("x", value)


@pytest.mark.parametrize("value", [[1.0, 2.0j, 3.0], ["1", "2", "3"], np.array(["1.0"] * 3)])
def test_arrays_of_text_or_complex_values_are_refused(value):
    with pytest.raises(ValueError, match="v must be 3 real numbers"):
        validation.vector("v", value)
    with pytest.raises(ValueError, match="q must be real numbers of shape"):
        Arm().forward_kinematics(value)


def test_the_magnitude_limit_lets_physical_values_pass_and_refuses_absurd_ones():
    rng = np.random.default_rng(212)
    limit = validation.MAGNITUDE_LIMIT
    big = float(rng.uniform(0.1, 0.9)) * limit
    assert validation.finite_number("x", -big) == -big
    assert validation.positive("x", 1.0 / big) == 1.0 / big
    np.testing.assert_array_equal(validation.vector("v", [big, -big, 3.0]), [big, -big, 3.0])
    for check in (validation.finite_number, validation.positive, validation.non_negative):
        with pytest.raises(ValueError, match="x must be at most 1e[+]100 in magnitude"):
            check("x", 3.0 * limit)
    with pytest.raises(ValueError, match="x must be at least 1e-100"):
        validation.positive("x", 1e-300)
    with pytest.raises(ValueError, match=r"s must be at most .* at index \(1, 0\)"):
        validation.series("s", [[1.0, 2.0], [-1e300, 0.0]], 2)
    with pytest.raises(ValueError, match="n must be at most"):
        validation.count("n", 10**200)
    with pytest.raises(ValueError, match="threshold must be a torque in N m"):
        validation.per_joint("threshold", [1.0, 1e-300, 2.0], "a torque in N m")
    with pytest.raises(ValueError, match="q must be at most"):
        Arm().mass_matrix(np.full((2, 3), 1e200))


def test_arm_parameters_refuse_complex_and_text_fields():
    for field, value in (("friction", (0.1, 0.2j, 0.0)), ("l", ("0.5", "0.5", "0.5")),
                         ("g0", 9.81 + 0.1j), ("g0", "9.81"), ("m", (3.0, 2.0, 1e300))):
        with pytest.raises(ValueError, match=f"^{field} must be"):
            ArmParams(**{field: value})


@pytest.mark.parametrize(("arguments", "message"), [
    ((1.0, 1.0, 0.0, 1e300), "duration must be at most 1e[+]100"),
    ((1.0, 1.0, 0.0, -1e300), "duration must be at most 1e[+]100"),
    ((1.0, 1.0, 0.0, 1e-300), "duration must be at least 1e-100"),
    ((1.0, 1.0, 1e300, 1.0), "t_start must be at most 1e[+]100"),
    ((1.0, 1.0 + 1j, 0.0, 1.0), "x_end must be a vector of real numbers"),
    (([0.0, 1e300], [1.0, 1.0], 0.0, 1.0), "x_start must be at most 1e[+]100"),
])
def test_minimum_jerk_refuses_absurd_durations_and_complex_ends_by_name(arguments, message):
    start, end, t_start, duration = arguments
    with pytest.raises(ValueError, match=message):
        minimum_jerk(np.atleast_1d(start), np.atleast_1d(end), t_start, duration)


def test_minimum_jerk_at_the_extremes_it_accepts_stays_finite():
    rng = np.random.default_rng(213)
    limit = validation.MAGNITUDE_LIMIT
    for duration, delta in ((1.0 / limit, limit), (limit, limit), (1.0 / limit, 1.0 / limit)):
        move = minimum_jerk([0.0, -0.4 * delta], [0.5 * delta, 0.3 * delta], 0.0, duration)
        t = np.sort(rng.uniform(-0.5, 1.5, 9)) * 0.6 * duration  # within the limit
        for value in move(t):
            assert np.isfinite(value).all()


def test_time_limits_take_infinities_and_refuse_nan_flags_and_text():
    assert validation.time_limit("t", math.inf) == math.inf
    assert validation.time_limit("t", -math.inf) == -math.inf
    assert validation.time_limit("t", np.float32(2.5)) == 2.5
    for bad in (math.nan, True, "1.0", 1j, 1e300):
        with pytest.raises(ValueError, match="t must be"):
            validation.time_limit("t", bad)
    with pytest.raises(ValueError, match="on_at must be a number in s"):
        Switched(gravity_compensation, on_at="1.0")
    assert Switched(gravity_compensation, on_at=-math.inf).is_on(-1e9)
    assert switch_times(None) == ()
    with pytest.raises(ValueError, match="controller must be callable"):
        switch_times("fast")


# -- gains: symmetric and positive semidefinite, as DampedJointPD's ---------------------------


def _with_eigenvalues(rng, w):
    """A full matrix Q diag(w) Q^T: its eigenvalues are w by construction."""
    Q, _ = np.linalg.qr(rng.normal(size=(len(w), len(w))))
    return (Q * np.asarray(w)) @ Q.T


@pytest.mark.parametrize("build", [
    lambda K: JointPD(K, 2.0, [0.1, 0.2, 0.3]),
    lambda K: JointPD(5.0, K, [0.1, 0.2, 0.3]),
    lambda K: IKController([0.8, 0.5, 0.3], K, 2.0),
    lambda K: IKController([0.8, 0.5, 0.3], 5.0, K),
    lambda K: pd_equilibrium(Arm(), K, [0.1, 0.2, 0.3]),
])
def test_joint_gains_that_are_not_positive_semidefinite_are_refused_with_the_eigenvalue(build):
    rng = np.random.default_rng(214)
    w = np.array([float(rng.uniform(20.0, 50.0)), float(rng.uniform(1.0, 5.0)),
                  -float(rng.uniform(0.5, 3.0))])
    K = _with_eigenvalues(rng, w)
    with pytest.raises(ValueError, match=f"must be positive semidefinite, but its smallest "
                                         f"eigenvalue is {w.min():.3g}"):
        build(K)
    skew = K + np.triu(np.full((3, 3), float(rng.uniform(0.5, 2.0))), 1)
    with pytest.raises(ValueError, match="must be symmetric"):
        build(skew)
    with pytest.raises(ValueError, match="smallest eigenvalue is -1"):
        build([4.0, -1.0, 2.0])  # given as its diagonal


def test_joint_pd_takes_what_damped_joint_pd_takes_and_refuses_what_it_refuses():
    rng = np.random.default_rng(215)
    Kp = random_spd(rng, condition=30.0, scale=5.0)
    JointPD(Kp, random_spd(rng, rank=2), [0.1, -0.2, 0.3])  # a damping of rank 2 is fine
    DampedJointPD(Kp, 0.7, [0.1, -0.2, 0.3])
    indefinite = _with_eigenvalues(rng, [30.0, 4.0, -2.0])
    for build in (lambda: JointPD(indefinite, 1.0, np.zeros(3)),
                  lambda: DampedJointPD(indefinite, 0.7, np.zeros(3))):
        with pytest.raises(ValueError, match=r"^Kp must be positive (semi)?definite, but its "
                                             r"smallest eigenvalue is -2"):
            build()


# -- never NaN: "never" is inf ----------------------------------------------------------------


def test_a_response_that_never_arrives_has_infinite_rise_settling_and_decay_times():
    rng = np.random.default_rng(216)
    t = np.sort(rng.uniform(0.0, 2.0, 40))
    creeping = 0.3 * t / t[-1]  # towards 1, reaching 30 % at the end
    info = step_info(t, creeping, 1.0)
    assert info.rise_time == math.inf and info.settling_time == math.inf
    assert info.overshoot == 0.0
    assert rise_time(t, creeping, 1.0, low=0.0, high=0.2) < math.inf  # 20 % is reached
    assert decay_time(t, 1.0 + creeping, 0.5) == math.inf
    r = np.zeros((len(t), 3))
    assert detection_delay(t, r, 0.1, float(t[5])) == math.inf  # missed


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 12).flatmap(lambda n: st.tuples(
    st.lists(st.floats(1e-3, 10.0), min_size=n, max_size=n),
    st.lists(st.floats(-1e99, 1e99) | st.floats(-1.0, 1.0) | st.sampled_from([0.0, 5e-324]),
             min_size=n, max_size=n),
    st.floats(-1e99, 1e99) | st.floats(-1.0, 1.0))))
def test_step_measures_never_return_nan(data):
    steps, y, y_final = data
    t = np.cumsum(steps)
    try:
        values = [rise_time(t, y, y_final), settling_time(t, y, y_final),
                  step_info(t, y, y_final).overshoot]
    except ValueError as error:
        assert "y_final" in str(error) or "step" in str(error)
        return
    assert not any(math.isnan(v) for v in values), values
    assert values[2] >= 0.0 and math.isfinite(values[2])


# -- names and results --------------------------------------------------------------------------


def test_labels_states_and_the_signals_of_a_result():
    assert validation.label("name", "ik") == "ik"
    for bad in ("", None, 3):
        with pytest.raises(ValueError, match="name must be a non-empty string"):
            validation.label("name", bad)

    class Result:
        t = np.arange(3.0)
        signals = {"r": np.ones((3, 3))}

    np.testing.assert_array_equal(validation.signal_of(Result(), "r"), np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"name must be the name of a block .* \['r'\]"):
        validation.signal_of(Result(), "detection")
    with pytest.raises(ValueError, match="result must be a planar3dof.SimulationResult"):
        validation.signal_of({"r": 1}, "r")
    with pytest.raises(ValueError, match="state must be a planar3dof.RobotState, got dict"):
        validation.check_state({})
