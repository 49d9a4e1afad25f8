"""Nullspace damping and singularity avoidance (lab 2.5), checked by independent routes.

The projectors' guarantees are checked on random states of random unequal arms with
matrices built here from the Jacobian and the mass matrix (pseudo-inverse by
numpy's SVD, accelerations by solving M qdd = tau); the avoidance torque against
central differences of a potential computed here from det(J J^T).
"""

import math

import numpy as np
import pytest

from planar3dof import Arm, ArmParams, RobotState, simulate
from planar3dof.control import (
    ControllerSum,
    NullspaceDamping,
    SingularityAvoidance,
    TranslationalImpedance,
    gravity_compensation,
)
from strategies import central_difference, random_arm, random_spd


def regular_state(arm, rng):
    """A random state whose translational Jacobian is far from singular."""
    while True:
        q = rng.uniform(-math.pi, math.pi, 3)
        J = arm.jacobian(q)[:2]
        if np.linalg.svd(J, compute_uv=False)[-1] > 0.1:
            return RobotState(arm, q, rng.uniform(-2.0, 2.0, 3))


@pytest.mark.parametrize("seed", range(6))
def test_moore_penrose_nullspace_torque_has_no_cartesian_force(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    state = regular_state(arm, rng)
    D_n = random_spd(rng, 3)
    tau = NullspaceDamping(D_n)(0.0, state)
    J = arm.jacobian(state.q)[:2]
    assert np.abs(np.linalg.pinv(J).T @ tau).max() < 1e-12 * (1 + np.abs(tau).max())
    # it is the part of -D_n dq orthogonal to every task torque J^T F
    raw = -D_n @ state.dq
    F = np.linalg.lstsq(J.T, raw, rcond=None)[0]
    np.testing.assert_allclose(tau, raw - J.T @ F, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_dynamically_consistent_nullspace_torque_gives_the_tcp_no_acceleration(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    state = regular_state(arm, rng)
    tau = NullspaceDamping(random_spd(rng, 3), "dynamically_consistent")(0.0, state)
    J = arm.jacobian(state.q)[:2]
    assert np.abs(J @ np.linalg.solve(arm.mass_matrix(state.q), tau)).max() < 1e-11
    # and, in general, the Moore-Penrose torque does accelerate the TCP
    tau_mp = NullspaceDamping(np.eye(3))(0.0, state)
    assert np.abs(J @ np.linalg.solve(arm.mass_matrix(state.q), tau_mp)).max() > 1e-6


def test_unprojected_damping_is_plain_joint_damping():
    rng = np.random.default_rng(1)
    arm = random_arm(1)
    state = regular_state(arm, rng)
    D_n = random_spd(rng, 3)
    np.testing.assert_allclose(NullspaceDamping(D_n, "none")(0.0, state), -D_n @ state.dq)


def test_moore_penrose_nullspace_damping_only_dissipates():
    rng = np.random.default_rng(2)
    arm = random_arm(2)
    for _ in range(20):
        state = regular_state(arm, rng)
        assert NullspaceDamping(3.0)(0.0, state) @ state.dq <= 1e-12


def test_nullspace_damping_stops_the_self_motion_and_leaves_the_tcp_alone():
    """Start on the target with a joint velocity that does not move the TCP."""
    arm = Arm(ArmParams(l=(0.6, 0.5, 0.35), m=(2.5, 1.6, 0.8), friction=(0.0, 0.0, 0.0)))
    q0 = np.deg2rad([10.0, 70.0, -50.0])
    x_d = arm.forward_kinematics(q0)[:2]
    J = arm.jacobian(q0)[:2]
    dq0 = np.linalg.svd(J)[2][-1]  # unit joint velocity in the nullspace of J_t
    impedance = TranslationalImpedance(np.diag([800.0, 500.0]), np.diag([60.0, 50.0]), x_d)
    runs = {}
    for name, projector in (("none", None), ("moore_penrose", "moore_penrose"),
                            ("dynamically_consistent", "dynamically_consistent")):
        parts = dict(impedance=impedance, gravity=gravity_compensation)
        if projector is not None:
            parts["nullspace"] = NullspaceDamping(2.0, projector)
        runs[name] = simulate(arm, ControllerSum(**parts), q0, dq0, t_final=3.0,
                              t_eval=np.linspace(0.0, 3.0, 301))
        assert runs[name].success
    speed = {k: np.linalg.norm(r.dq, axis=1) for k, r in runs.items()}
    assert speed["none"][-1] > 0.3 * speed["none"][0]  # undamped: it keeps moving
    for name in ("moore_penrose", "dynamically_consistent"):
        assert speed[name][-1] < 1e-6 * speed[name][0]  # damped: it stops
    tcp = {k: np.linalg.norm(r.x[:, :2] - x_d, axis=1).max() for k, r in runs.items()}
    # seen: 4.3 mm undamped (the self-motion's own velocity terms), 4.7 mm with the
    # Moore-Penrose projector (it accelerates the TCP), 0.08 mm dynamically consistent
    assert tcp["dynamically_consistent"] < 0.05 * tcp["none"]
    assert tcp["moore_penrose"] > 10.0 * tcp["dynamically_consistent"]


# ----------------------------------------------------------------- singularity avoidance


def translational_manipulability(arm, q):
    J = arm.jacobian(q)[:2]
    return math.sqrt(max(np.linalg.det(J @ J.T), 0.0))


def avoidance_potential(arm, q, k_s, m0):
    m = translational_manipulability(arm, q)
    return 0.5 * k_s * (m - m0) ** 2 if m < m0 else 0.0


@pytest.mark.parametrize("seed", range(6))
def test_avoidance_torque_is_minus_the_gradient_of_its_potential(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    k_s, m0 = rng.uniform(10.0, 500.0), rng.uniform(0.05, 0.3)
    avoidance = SingularityAvoidance(k_s, m0, projector="none")
    # near the stretched arm, where the potential acts
    q = np.array([rng.uniform(-3, 3), rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4)])
    state = RobotState(arm, q, np.zeros(3))
    expected = -central_difference(lambda s: avoidance_potential(arm, s, k_s, m0), q, h=1e-7)
    np.testing.assert_allclose(avoidance.unprojected(state), expected, atol=1e-5 * k_s)
    np.testing.assert_allclose(avoidance(0.0, state), avoidance.unprojected(state))
    assert avoidance.potential(state) == pytest.approx(avoidance_potential(arm, q, k_s, m0))


def test_avoidance_is_zero_away_from_the_singularity_and_continuous_at_m0():
    arm = random_arm(3)
    avoidance = SingularityAvoidance(200.0, 0.1)
    rng = np.random.default_rng(3)
    for _ in range(30):
        state = RobotState(arm, rng.uniform(-math.pi, math.pi, 3), rng.uniform(-1, 1, 3))
        if state.position.manipulability >= 0.1:
            assert not avoidance(0.0, state).any()
            assert avoidance.potential(state) == 0.0
    # along q2, through the threshold: torque and potential tend to zero from below
    q2 = np.linspace(0.02, 1.5, 3000)
    qs = np.stack([np.full_like(q2, 0.3), q2, np.full_like(q2, 0.2)], axis=1)
    torque = np.array([SingularityAvoidance(200.0, 0.1, projector="none").unprojected(
        RobotState(arm, q, np.zeros(3))) for q in qs])
    steps = np.abs(np.diff(torque, axis=0)).max()
    assert steps < 0.1  # N m between neighbouring samples: no jump at m = m0


def test_avoidance_projected_torque_leaves_the_tcp_alone():
    arm = random_arm(4)
    q = np.array([0.3, 0.35, -0.25])
    state = RobotState(arm, q, np.zeros(3))
    J = arm.jacobian(q)[:2]
    M = arm.mass_matrix(q)
    big = SingularityAvoidance(1000.0, 10.0, projector="dynamically_consistent")
    tau = big(0.0, state)
    assert np.abs(tau).max() > 1e-3
    assert np.abs(J @ np.linalg.solve(M, tau)).max() < 1e-10
    tau = SingularityAvoidance(1000.0, 10.0)(0.0, state)
    assert np.abs(np.linalg.pinv(J).T @ tau).max() < 1e-10


def test_avoidance_on_the_pose_manipulability_uses_the_elbow_only():
    arm = random_arm(6)
    l1, l2 = arm.params.l[:2]
    avoidance = SingularityAvoidance(50.0, 0.5 * l1 * l2, projector="none", task="pose")
    q = np.array([0.2, 0.3, -1.0])
    m = l1 * l2 * abs(math.sin(0.3))
    expected = 50.0 * (0.5 * l1 * l2 - m) * np.array([0.0, l1 * l2 * math.cos(0.3), 0.0])
    np.testing.assert_allclose(avoidance(0.0, RobotState(arm, q, np.zeros(3))), expected,
                               rtol=1e-12)


@pytest.mark.parametrize("bad, match", [
    (dict(k_s=0.0), "k_s must be positive"),
    (dict(m0=-1.0), "m0 must be positive"),
    (dict(projector="pinv"), "projector must be one of"),
    (dict(task="orientation"), "task must be"),
])
def test_avoidance_refuses_bad_arguments(bad, match):
    with pytest.raises(ValueError, match=match):
        SingularityAvoidance(**(dict(k_s=1.0, m0=0.1) | bad))


@pytest.mark.parametrize("bad, match", [
    (dict(D_n=-1.0), "D_n must be positive semidefinite"),
    (dict(D_n=[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "D_n must be symmetric"),
    (dict(projector="dyn"), "projector must be one of"),
])
def test_nullspace_damping_refuses_bad_arguments(bad, match):
    with pytest.raises(ValueError, match=match):
        NullspaceDamping(**(dict(D_n=1.0) | bad))
