import math

import numpy as np
import pytest
from hypothesis import given, settings
from scipy.integrate import solve_ivp

from planar3dof import POSITION, Arm, ArmParams, SingularityError
from strategies import (
    arms,
    central_difference,
    coriolis_vector_from_lagrange,
    joint_angles,
    joint_rates,
    kinetic_energy_from_links,
    mass_matrix_from_links,
    mass_matrix_rate,
    potential_from_heights,
    random_arm,
)

FAST = settings(max_examples=40, deadline=None)


@FAST
@given(arm=arms, q=joint_angles)
def test_mass_matrix_symmetric_positive_definite(arm, q):
    M = arm.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.0


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates)
def test_kinetic_energy_equals_energy_of_the_links(arm, q, dq):
    T_links = kinetic_energy_from_links(arm.params, q, dq)
    assert arm.kinetic_energy(q, dq) == pytest.approx(T_links, rel=1e-7, abs=1e-9)
    np.testing.assert_allclose(arm.mass_matrix(q), mass_matrix_from_links(arm.params, q),
                               rtol=1e-6, atol=1e-8)


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates)
def test_mdot_minus_2c_is_skew_symmetric(arm, q, dq):
    N = mass_matrix_rate(arm, q, dq) - 2 * arm.coriolis_matrix(q, dq)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates)
def test_coriolis_torque_equals_euler_lagrange(arm, q, dq):
    np.testing.assert_allclose(arm.coriolis_matrix(q, dq) @ dq,
                               coriolis_vector_from_lagrange(arm, q, dq), atol=1e-7)


@FAST
@given(arm=arms, q=joint_angles)
def test_gravity_is_gradient_of_potential_from_heights(arm, q):
    assert arm.potential_energy(q) == pytest.approx(potential_from_heights(arm.params, q),
                                                    abs=1e-12)
    grad = central_difference(lambda x: potential_from_heights(arm.params, x), q)
    np.testing.assert_allclose(arm.gravity(q), grad, atol=1e-7)


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates, tau=joint_rates, ext=joint_rates)
def test_forward_and_inverse_dynamics_invert_each_other(arm, q, dq, tau, ext):
    ddq = arm.forward_dynamics(q, dq, tau)
    np.testing.assert_allclose(arm.inverse_dynamics(q, dq, ddq), tau, atol=1e-9)
    np.testing.assert_allclose(arm.forward_dynamics(q, dq, tau, tau_ext=ext),
                               arm.forward_dynamics(q, dq, tau + ext), atol=1e-9)
    # eq. (4) with friction, assembled from the separately tested terms
    lhs = arm.mass_matrix(q) @ ddq + arm.coriolis_matrix(q, dq) @ dq + arm.gravity(q)
    np.testing.assert_allclose(lhs, tau + arm.friction_torque(dq), atol=1e-9)


def test_single_state_solver_agrees_with_numpy_batch_path():
    arm = random_arm(3, friction=(0.2, 0.1, 0.05))
    rng = np.random.default_rng(0)
    q, dq, tau = rng.uniform(-3, 3, (3, 50, 3))
    batch = arm.forward_dynamics(q, dq, tau)
    single = np.array([arm.forward_dynamics(*args) for args in zip(q, dq, tau)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    for name, args in [("mass_matrix", (q,)), ("coriolis_matrix", (q, dq)), ("gravity", (q,)),
                       ("kinetic_energy", (q, dq)), ("potential_energy", (q,)),
                       ("friction_torque", (dq,)), ("inverse_dynamics", (q, dq, tau))]:
        batch = getattr(arm, name)(*args)
        single = np.array([getattr(arm, name)(*a) for a in zip(*args)])
        np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("e_g", [(0.0, 1.0, 0.0), (0.28, 0.96, 0.0)])
def test_gravity_compensation_cancels_gravity_to_the_last_bit(e_g):
    """tau = g(q) at rest gives exactly zero acceleration: the compiled single-state
    dynamics and Arm.gravity share their arithmetic (Task 4 holds the arm exactly)."""
    p = random_arm(5).params
    arm = Arm(ArmParams(l=p.l, lc=p.lc, m=p.m, I=p.I, e_g=e_g))
    rng = np.random.default_rng(1)
    for q in rng.uniform(-4.0, 4.0, (200, 3)):
        np.testing.assert_array_equal(arm.forward_dynamics(q, np.zeros(3), arm.gravity(q)), 0.0)


def test_single_state_paths_refuse_what_the_checked_path_refuses():
    arm = Arm()
    for bad, message in ((np.array([0.0, np.nan, 0.0]), "q must be finite"),
                         (np.array([0.0, np.inf, 0.0]), "q must be finite"),
                         (np.zeros((3, 1)), r"q must have shape \(3,\) or \(\.\.\., 3\)"),
                         (np.array(["a", "b", "c"]), "q must be real numbers")):
        with pytest.raises(ValueError, match=message):
            arm.forward_dynamics(bad, np.zeros(3), np.zeros(3))
        with pytest.raises(ValueError, match=message):
            arm.gravity(bad)
    with pytest.raises(ValueError, match="tau must be finite"):
        arm.forward_dynamics(np.zeros(3), np.zeros(3), np.array([np.inf, 0.0, 0.0]))
    assert arm.forward_dynamics(np.zeros((1, 3)), np.zeros(3), np.zeros(3)).shape == (1, 3)


def _simulate_free_motion(arm, q0, dq0, t_final=5.0):
    def rhs(t, y):
        return np.concatenate([y[3:], arm.forward_dynamics(y[:3], y[3:], np.zeros(3))])

    sol = solve_ivp(rhs, (0.0, t_final), np.concatenate([q0, dq0]), method="DOP853",
                    rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success
    y = sol.sol(np.linspace(0.0, t_final, 501)).T
    q, dq = y[:, :3], y[:, 3:]
    return q, dq, arm.kinetic_energy(q, dq) + arm.potential_energy(q)


def test_free_motion_without_friction_conserves_energy():
    arm = random_arm(7)
    q, dq, E = _simulate_free_motion(arm, np.array([-1.0, -0.5, 0.35]), np.array([0.5, -1, 2]))
    scale = arm.kinetic_energy(q, dq).max()
    assert scale > 1.0  # the arm really moves
    assert np.abs(E - E[0]).max() / scale < 1e-8


def test_friction_dissipates_exactly_the_friction_power():
    arm = random_arm(11, friction=(0.3, 0.2, 0.1))
    kf = np.asarray(arm.params.friction)

    def rhs(t, y):  # state augmented with the dissipated energy
        dq = y[3:6]
        return np.concatenate([dq, arm.forward_dynamics(y[:3], dq, np.zeros(3)),
                               [kf @ dq**2]])

    sol = solve_ivp(rhs, (0, 5), [-1.0, -0.5, 0.35, 0.5, -1, 2, 0], method="DOP853",
                    rtol=1e-11, atol=1e-11, t_eval=np.linspace(0, 5, 501))
    q, dq, lost = sol.y[:3].T, sol.y[3:6].T, sol.y[6]
    E = arm.kinetic_energy(q, dq) + arm.potential_energy(q)
    assert np.all(np.diff(E) <= 1e-9)
    assert E[-1] < E[0] - 1.0
    np.testing.assert_allclose(E + lost, E[0], atol=1e-7 * abs(E[0]) + 1e-8)


def test_gravity_torques_of_the_stretched_horizontal_arm_by_statics():
    p = ArmParams(l=(0.7, 0.5, 0.3), lc=(0.3, 0.2, 0.1), m=(3.0, 2.0, 1.0))
    arm = Arm(p)
    # torque about each joint = g0 * sum of (mass x horizontal lever arm) of the links beyond it
    expected = 9.81 * np.array([3.0 * 0.3 + 2.0 * (0.7 + 0.2) + 1.0 * (0.7 + 0.5 + 0.1),
                                2.0 * 0.2 + 1.0 * (0.5 + 0.1),
                                1.0 * 0.1])
    np.testing.assert_allclose(arm.gravity([0.0, 0.0, 0.0]), expected, rtol=1e-14)
    np.testing.assert_allclose(arm.gravity([math.pi, 0.0, 0.0]), -expected, rtol=1e-14)
    # with gravity along -x instead, the same arm feels no torque
    side = Arm(ArmParams(l=p.l, lc=p.lc, m=p.m, e_g=(1.0, 0.0, 0.0)))
    np.testing.assert_allclose(side.gravity([0.0, 0.0, 0.0]), 0.0, atol=1e-14)


@pytest.mark.parametrize("q1", [math.pi / 2, -math.pi / 2])
def test_vertical_arm_feels_no_gravity_torque(q1):
    arm = random_arm(5)
    np.testing.assert_allclose(arm.gravity([q1, 0.0, 0.0]), 0.0, atol=1e-13)
    np.testing.assert_allclose(arm.forward_dynamics([q1, 0, 0], [0, 0, 0], [0, 0, 0]), 0.0,
                               atol=1e-12)


def test_hanging_arm_is_the_minimum_of_potential_energy():
    arm = random_arm(5)
    rng = np.random.default_rng(2)
    U_rest = arm.potential_energy([-math.pi / 2, 0.0, 0.0])
    assert np.all(arm.potential_energy(rng.uniform(-3.14, 3.14, (200, 3))) > U_rest)


def test_cartesian_mass_matrix_is_the_inertia_felt_at_the_tcp():
    arm = random_arm(9)
    q = np.array([0.4, 1.1, -0.7])
    J = arm.jacobian(q)
    Lam = arm.cartesian_mass_matrix(q)
    # kinetic energy is the same whether written in joint or in Cartesian velocities
    dq = np.array([0.3, -0.8, 1.2])
    dx = J @ dq
    assert 0.5 * dx @ Lam @ dx == pytest.approx(arm.kinetic_energy(q, dq), rel=1e-12)
    Lt = arm.cartesian_mass_matrix(q, task="position")
    assert Lt.shape == (2, 2)
    np.testing.assert_allclose(Lt, Lt.T, rtol=1e-12)
    # a force F at the TCP accelerates it by Lt^-1 F (from rest, without gravity)
    F = np.array([1.0, -2.0])
    ddq = np.linalg.solve(arm.mass_matrix(q), J[:2].T @ F)
    np.testing.assert_allclose(J[:2] @ ddq, np.linalg.solve(Lt, F), rtol=1e-10)
    with pytest.raises(SingularityError, match="singular") as info:
        arm.cartesian_mass_matrix([0.2, 0.0, 0.5])
    assert isinstance(info.value, ValueError)  # old callers catch ValueError
    np.testing.assert_allclose(arm.cartesian_mass_matrix(q, task=POSITION), Lt, rtol=1e-15)
    with pytest.raises(ValueError, match="task must be"):
        arm.cartesian_mass_matrix(q, task="x")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda a: a.mass_matrix([0, 0]), r"q must have shape"),
        (lambda a: a.coriolis_matrix([0, 0, 0], [0, 0]), r"dq must have shape"),
        (lambda a: a.gravity([0, math.nan, 0]), "q must be finite"),
        (lambda a: a.friction_torque([math.inf, 0, 0]), "dq must be finite"),
        (lambda a: a.forward_dynamics([0, 0, 0], [0, 0, 0], [0, 0]), r"tau must have shape"),
        (lambda a: a.forward_dynamics([0, 0, 0], [0, 0, 0], [0, 0, 0], [0, math.nan, 0]),
         "tau_ext must be finite"),
        (lambda a: a.forward_dynamics(np.zeros((2, 3)), np.zeros((3, 3)), [0, 0, 0]),
         "do not broadcast"),
        (lambda a: a.inverse_dynamics([0, 0, 0], [0, 0, 0], [0, 0, math.nan]),
         "ddq must be finite"),
        (lambda a: a.kinetic_energy([0, 0, 0], np.zeros((2, 2))), "dq must have shape"),
        (lambda a: a.potential_energy(None), "q must"),
        (lambda a: a.cartesian_mass_matrix([0, 0]), "q must have shape"),
    ],
)
def test_bad_dynamics_arguments_name_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call(Arm())
