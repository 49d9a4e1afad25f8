"""Computable claims of the worked answers to section 2.7 (collision detection).

Random, unequal arms; the momentum law is checked by finite differences of
p = M(q) dq along the motion, the observer against the first-order lag it
should be, the naive estimators against what their formulas predict.
"""


import numpy as np
import pytest

from planar3dof import RobotState, simulate
from planar3dof.collision import identify_force, isolate
from planar3dof.control import CollisionReaction, gravity_compensation
from planar3dof.disturbances import JointTorque, Pulse
from planar3dof.observer import MomentumObserver, torque_from_measurements, torque_from_trajectory
from strategies import random_arm

SEEDS = range(5)
FRICTION = (0.3, 0.2, 0.1)


# -- Problem 2.7.1: only the external torque, friction modelled ------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_7_1_subtracting_the_friction_model_leaves_only_tau_ext(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed, friction=FRICTION)
    q, dq = rng.uniform(-np.pi, np.pi, (2, 3)), rng.normal(size=(2, 3))
    tau, tau_ext = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    t = np.array([0.0, 1e-3])
    # a state with a constant acceleration, so the difference quotient is exact
    ddq = np.array([arm.forward_dynamics(q[0], dq[0], tau[0], tau_ext[0])] * 2)
    dq[1] = dq[0] + 1e-3 * ddq[0]
    q[1] = q[0]  # only dq and ddq enter the check below at sample 0
    est = torque_from_measurements(arm, t, q, dq, tau, friction="model")[0]
    np.testing.assert_allclose(est, tau_ext[0], atol=1e-8)
    naive = torque_from_measurements(arm, t, q, dq, tau, friction="ignore")[0]
    np.testing.assert_allclose(naive, tau_ext[0] + arm.friction_torque(dq[0]), atol=1e-8)
    np.testing.assert_allclose(arm.friction_torque(dq[0]), -np.array(FRICTION) * dq[0])


# -- Problem 2.7.2: the two naive estimators ----------------------------------------------

def test_2_7_2_differentiating_noisy_velocities_amplifies_noise_by_1_over_sqrt2_T():
    arm = random_arm(3)
    rng = np.random.default_rng(0)
    T, n, sigma = 1e-3, 4000, 1e-3
    q0 = np.array([0.3, 1.0, -0.6])
    t = T * np.arange(n)
    q = np.tile(q0, (n, 1))
    dq = sigma * rng.normal(size=(n, 3))  # at rest, measured with noise
    tau = np.tile(arm.gravity(q0), (n, 1))
    est = torque_from_measurements(arm, t, q, dq, tau)[1:-1]
    M = arm.mass_matrix(q0)
    predicted = sigma / (np.sqrt(2) * T) * np.linalg.norm(M, axis=1)
    np.testing.assert_allclose(est.std(axis=0), predicted, rtol=0.1)
    assert (est.std(axis=0) > 100 * sigma * np.abs(M).max()).all()  # far above the noise


def test_2_7_2_the_causal_backward_difference_amplifies_noise_by_sqrt2_over_T():
    """Online: (dq_k - dq_{k-1}) / T, noise sqrt(2) sigma / T (1414 sigma at 1 kHz), twice
    the central difference's; the central one (the library's, offline) needs a later sample."""
    arm = random_arm(4)
    rng = np.random.default_rng(1)
    T, n, sigma = 1e-3, 20000, 1e-3
    assert np.sqrt(2) / T == pytest.approx(1414.2, abs=0.05)
    assert 1 / (np.sqrt(2) * T) == pytest.approx(707.1, abs=0.05)
    q0 = np.array([-0.4, 0.9, 1.3])
    M = arm.mass_matrix(q0)
    dq = sigma * rng.normal(size=(n, 3))  # at rest, measured with noise
    ddq_backward = np.diff(dq, axis=0) / T  # sample k uses k and k - 1 only
    est = ddq_backward @ M.T  # M ddq; C dq is second order in the noise, g - tau cancels
    predicted = np.sqrt(2) * sigma / T * np.linalg.norm(M, axis=1)
    np.testing.assert_allclose(est.std(axis=0), predicted, rtol=0.03)
    ddq_central = (dq[2:] - dq[:-2]) / (2 * T)
    ratio = ddq_backward.std(axis=0) / ddq_central.std(axis=0)
    np.testing.assert_allclose(ratio, 2.0, rtol=0.05)
    # causality: change the velocity at sample k + 1 and look at the estimate at sample k
    k, m = 50, 200
    t = T * np.arange(m)
    q = np.tile(q0, (m, 1))
    tau = np.tile(arm.gravity(q0), (m, 1))
    later = dq[:m].copy()
    later[k + 1] += 0.1
    central_before = torque_from_measurements(arm, t, q, dq[:m], tau)[k]
    central_after = torque_from_measurements(arm, t, q, later, tau)[k]
    assert np.abs(central_after - central_before).max() > 1.0  # sees the future sample
    np.testing.assert_array_equal(np.diff(later, axis=0)[k - 1], np.diff(dq[:m], axis=0)[k - 1])


@pytest.mark.parametrize("seed", SEEDS)
def test_2_7_2_from_the_trajectory_a_tracking_error_looks_like_an_external_torque(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q_d, dq_d, ddq_d = rng.normal(size=(3, 3))
    q = q_d + rng.normal(scale=0.05, size=3)  # the arm lags behind, no contact at all
    tau = arm.inverse_dynamics(q, dq_d, ddq_d)  # what really drives it, tau_ext = 0
    est = torque_from_trajectory(arm, q_d[None], dq_d[None], ddq_d[None], tau[None])[0]
    assert np.abs(est).max() > 1e-3
    np.testing.assert_allclose(est, arm.inverse_dynamics(q_d, dq_d, ddq_d) - tau, atol=1e-12)


# -- Problem 2.7.3: the rate of the generalised momentum ---------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_7_3_momentum_rate_needs_no_acceleration(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed, friction=FRICTION)
    q, dq = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3)
    tau, tau_ext = rng.normal(size=3), rng.normal(size=3)
    ddq = arm.forward_dynamics(q, dq, tau, tau_ext)
    h = 1e-6  # p = M(q) dq differentiated along the motion (q, dq) -> (q + h dq, dq + h ddq)
    dp = (arm.mass_matrix(q + h * dq) @ (dq + h * ddq)
          - arm.mass_matrix(q - h * dq) @ (dq - h * ddq)) / (2 * h)
    C = arm.coriolis_matrix(q, dq)
    expected = tau + arm.friction_torque(dq) + C.T @ dq - arm.gravity(q) + tau_ext
    np.testing.assert_allclose(dp, expected, atol=1e-6)
    dM = (arm.mass_matrix(q + h * dq) - arm.mass_matrix(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(dM, C + C.T, atol=1e-6)  # the property used


# -- Problems 2.7.4 and 2.7.5: the observer and its dynamics -----------------------------

def _step_response(arm, gain, t_final=0.06, rate=1000.0, size=(1.5, -1.0, 0.5)):
    observer = MomentumObserver(arm, gain)
    push = JointTorque(Pulse(0.0, 10.0, list(size)))
    result = simulate(arm, gravity_compensation, np.array([0.2, 0.9, -0.4]), t_final=t_final,
                      sample_rate=rate, tau_ext=push, blocks={"r": observer})
    return result.t, result.signals["r"], np.array(size)


@pytest.mark.parametrize("gain_T", [0.05, 0.3, 1.5])
def test_2_7_5_residual_is_a_first_order_lag_stable_below_K_I_T_2(gain_T):
    arm = random_arm(2, friction=FRICTION)
    t, r, size = _step_response(arm, gain_T * 1000.0)
    n = np.round(t * 1000.0).astype(int)
    expected = (1.0 - (1.0 - gain_T) ** n)[:, None] * size
    np.testing.assert_allclose(r, expected, atol=0.01 * np.abs(size).max())
    if gain_T > 1.0:  # alternates around the step
        assert (np.abs(r[1:6, 0]) > size[0]).any()


def test_2_7_5_sixty_three_percent_after_one_time_constant_and_gain_limit():
    arm = random_arm(4)
    t, r, size = _step_response(arm, 50.0, t_final=0.025)
    k = np.argmin(np.abs(t - 1 / 50.0))
    np.testing.assert_allclose(r[k] / size, 1 - np.exp(-1.0), atol=0.01)
    with pytest.raises(ValueError, match="unstable"):
        MomentumObserver(arm, 2000.0).start(0.0, RobotState(arm, np.zeros(3), np.zeros(3)),
                                            1e-3)


def test_2_7_4_ignoring_friction_the_residual_reports_minus_K_f_dq():
    arm = random_arm(5, friction=FRICTION)
    obs_model, obs_ignore = MomentumObserver(arm, 100.0), MomentumObserver(arm, 100.0, "ignore")
    result = simulate(arm, gravity_compensation, np.array([0.2, 0.9, -0.4]),
                      dq0=np.array([1.0, -1.0, 2.0]), t_final=0.2, sample_rate=1000.0,
                      blocks={"m": obs_model, "i": obs_ignore})
    k = len(result.t) // 2
    assert np.abs(result.signals["m"][k:]).max() < 0.01
    np.testing.assert_allclose(result.signals["i"][-1], arm.friction_torque(result.dq[-1]),
                               atol=0.02)


# -- Problem 2.7.6: reactions, isolation, identification ---------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_7_6_isolation_and_identification_of_a_force_on_a_link(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = rng.uniform(-np.pi, np.pi, 3)
    q[1] = rng.uniform(0.5, 2.5)
    link, F = 1, rng.normal(scale=10.0, size=2)
    d = 0.5 * arm.params.l[link]
    h = 1e-6  # Jacobian of the contact point by differences of its position
    J_c = np.column_stack([(arm.link_point(q + h * e, link, d) - arm.link_point(q - h * e, link, d))
                           / (2 * h) for e in np.eye(3)])
    tau_ext = J_c.T @ F
    assert abs(tau_ext[2]) < 1e-8  # joints beyond the contact feel nothing
    assert isolate(tau_ext, 1e-3) == link
    np.testing.assert_allclose(identify_force(arm, q, tau_ext, link, d), F, atol=1e-6)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_7_6_on_link_1_only_the_normal_force_is_identified_and_the_point_must_be_known(seed):
    rng = np.random.default_rng(40 + seed)
    arm = random_arm(seed)
    q = rng.uniform(-np.pi, np.pi, 3)
    q[1] = rng.uniform(0.5, 2.5) * rng.choice([-1.0, 1.0])
    F = rng.normal(scale=10.0, size=2)
    s = rng.uniform(0.2, 0.9) * arm.params.l[0]
    h = 1e-6
    J_c = np.column_stack([(arm.link_point(q + h * e, 0, s) - arm.link_point(q - h * e, 0, s))
                           / (2 * h) for e in np.eye(3)])
    assert np.linalg.matrix_rank(J_c, tol=1e-8) == 1
    along = np.array([np.cos(q[0]), np.sin(q[0])])  # the direction of link 1
    normal = np.array([-along[1], along[0]])
    r = J_c.T @ F
    np.testing.assert_allclose(r, [s * normal @ F, 0.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(identify_force(arm, q, r, 0, s), (normal @ F) * normal, atol=1e-6)
    np.testing.assert_allclose(J_c.T @ along, 0.0, atol=1e-8)  # a push along the link: no residual
    # a contact on link 2 (rank 2 there) is identified, but only at the right point
    d = 0.6 * arm.params.l[1]
    J_2 = np.column_stack([(arm.link_point(q + h * e, 1, d) - arm.link_point(q - h * e, 1, d))
                           / (2 * h) for e in np.eye(3)])
    assert np.linalg.matrix_rank(J_2, tol=1e-8) == 2
    r = J_2.T @ F
    np.testing.assert_allclose(identify_force(arm, q, r, 1, d), F, atol=1e-6)
    wrong = identify_force(arm, q, r, 1, 0.3 * arm.params.l[1])
    assert np.linalg.norm(wrong - F) > 0.05 * np.linalg.norm(F)


def test_2_7_6_reactions_stop_float_reflex():
    arm = random_arm(1)
    residual = np.array([1.0, -2.0, 0.5])
    q = np.array([0.2, 0.8, -0.3])
    q_c = q + np.array([0.05, -0.02, 0.01])  # where the detector latched the contact
    detected = np.array([1.0, 1.0, 0.3, *q_c])  # detected, link 1, at 0.3 s
    state = RobotState(arm, q, np.array([0.5, -0.2, 0.1]),
                       signals={"r": residual, "detection": detected})
    g = arm.gravity(state.q)

    def nominal(t, s):
        return np.full(3, 99.0)

    np.testing.assert_allclose(CollisionReaction(nominal, "float")(0.0, state), g)
    reflex = CollisionReaction(nominal, "reflex", K_R=2.0)(0.0, state)
    np.testing.assert_allclose(reflex, g + 2.0 * residual)
    assert (reflex - g) @ residual > 0  # pushes along the estimated contact torque
    stop = CollisionReaction(nominal, "stop", Kp=200.0, Kd=30.0)
    np.testing.assert_allclose(stop(0.0, state), g + 200.0 * (q_c - q) - 30.0 * state.dq)
    state.signals = {"r": residual, "detection": np.array([0.0, -1.0, *[np.nan] * 4])}
    np.testing.assert_allclose(CollisionReaction(nominal)(0.0, state), 99.0)
