r"""External-torque estimation: the momentum observer and the naive estimators (lab 2.7).

The external torque :math:`\tau_{ext}` (a collision, a push) enters the
dynamics like the motor torque,

.. math:: M(q)\ddot q + C(q, \dot q)\dot q + g(q) = \tau + \tau_f + \tau_{ext},

with :math:`\tau_f` the joint friction. Two ways to estimate it:

* **Naive** (Problem 2.7.2): evaluate the left-hand side with the model and
  subtract the commanded torque. From the measurements (eq. 18a) this needs the
  joint acceleration, which is not measured: differentiating the measured
  velocity amplifies its noise by about :math:`1/T`. From the desired trajectory
  (eq. 18b) no differentiation is needed, but the estimate is blind to how
  well the arm follows: a tracking error looks like an external torque and a
  collision that the controller fights looks like none.
  :func:`torque_from_measurements`, :func:`torque_from_trajectory`.
* **Momentum observer** (Problems 2.7.3-2.7.5): the generalised momentum
  :math:`p = M(q)\dot q` changes as (with :math:`\dot M = C + C^T`, the
  Christoffel property)

  .. math:: \dot p = \tau + \tau_f + C^T(q, \dot q)\dot q - g(q) + \tau_{ext},

  which needs no acceleration. The observer integrates the known part of this
  and feeds back the difference: :math:`r = K_I (p - \hat p)`,
  :math:`\dot{\hat p} = \tau + \tau_f + C^T\dot q - g + r`. Then
  :math:`\dot r = K_I(\tau_{ext} - r)`: each residual follows its external
  torque like a first-order lag with time constant :math:`1/K_I`, decoupled
  joint by joint. :class:`MomentumObserver` runs it in either mode of the loop.
"""

from __future__ import annotations

import numpy as np

from .state import RobotState
from .validation import check_arm, finite_array, per_joint, positive, series, time_samples

__all__ = ["MomentumObserver", "torque_from_measurements", "torque_from_trajectory",
           "FRICTION_MODES"]

#: How the observer treats joint friction: ``"model"`` adds the modelled friction
#: torque to the known part of :math:`\dot p`; ``"ignore"`` leaves it out, so the
#: residual contains the friction (the lab's Fig. 4 situation).
FRICTION_MODES = ("model", "ignore")


class MomentumObserver:
    r"""Momentum observer of the external joint torques, a block (Problems 2.7.3-2.7.5).

    **Continuous mode** (``simulate`` without ``sample_rate``): the block's
    continuous state is the momentum estimate :math:`\hat p`, integrated with the
    plant,

    .. math::
        \dot{\hat p} = \tau + \beta(q, \dot q) + r, \qquad r = K_I\,(p - \hat p),

    with :math:`p = M(q)\dot q`, :math:`\beta = C^T(q, \dot q)\dot q - g(q)
    + \tau_f(\dot q)` (the friction term only with ``friction="model"``) and
    :math:`\tau` the commanded torque. Then :math:`\dot r = K_I (\tau_{ext} - r)`
    exactly: from :math:`\hat p(0) = p(0)` a step of :math:`\tau_{ext}` at
    :math:`t = 0` gives :math:`r(t) = \tau_{ext} (1 - e^{-K_I t})`, joint by joint.

    **Sampled mode** (``sample_rate=...``): at the sample times :math:`t_k = kT`
    it computes, from the measured state and the commanded torque only (never
    the true external torque),

    .. math::
        \hat p_k = \hat p_{k-1} + T\,\big(\tau_{k-1} + \beta_{k-1} + r_{k-1}\big),
        \qquad r_k = K_I\,(p_k - \hat p_k),

    with :math:`\beta` evaluated at the previous sample (forward Euler) and
    :math:`\tau_{k-1}` the torque that acted over the interval just ended (what
    :func:`~planar3dof.simulate` passes to ``update``). The memory starts from
    the first measurement, :math:`\hat p_0 = p_0 = M(q_0)\dot q_0` and
    :math:`r_0 = 0`, so that the residual does not jump at :math:`t = 0` when the
    arm starts moving.

    **Dynamics of the sampled estimate** (Problem 2.7.5). Up to the integration
    error of one sample, :math:`r_k = r_{k-1} + K_I T (\tau_{ext} - r_{k-1})`:
    after a step of :math:`\tau_{ext}` each residual reaches
    :math:`1 - (1 - K_I T)^n` of it after ``n`` samples. This is stable only for
    :math:`0 < K_I T < 2` (refused otherwise); for :math:`K_I T \le 1` it
    approaches the step without overshoot, like the continuous lag with time
    constant :math:`\approx 1/K_I` (63 % after :math:`1/K_I`); for
    :math:`1 < K_I T < 2` it alternates around it. The larger :math:`K_I`, the
    faster the detection and the more measurement noise passes into :math:`r`
    (Tasks 24-25).

    :math:`C^T\dot q` must come from the Christoffel :math:`C` of the model:
    another factorisation with the same :math:`C\dot q` gives a false residual in
    free motion, because only the Christoffel one satisfies :math:`\dot M = C + C^T`.

    The object holds the configuration only; the memory of a run
    (:math:`\hat p`, and in sampled mode :math:`\beta` and :math:`r` of the last
    sample) is held by the simulation (:mod:`planar3dof.blocks`).

    Parameters
    ----------
    model : Arm
        The observer's model of the arm.
    gain : float or array_like, shape (3,)
        :math:`K_I` in 1/s, positive.
    friction : {"model", "ignore"}
        Whether the model's joint friction is part of the known torques
        (:data:`FRICTION_MODES`).

    Examples
    --------
    A 2 N m push on joint 2 from 0.1 s on, seen with :math:`K_I = 50` 1/s at 1 kHz:

    >>> import numpy as np
    >>> from planar3dof import Arm, simulate
    >>> from planar3dof.control import gravity_compensation
    >>> from planar3dof.disturbances import JointTorque, Pulse
    >>> arm = Arm()
    >>> observer = MomentumObserver(arm, 50.0)
    >>> push = JointTorque(Pulse(0.1, 1.0, [0.0, 2.0, 0.0]))
    >>> r = simulate(arm, gravity_compensation, np.zeros(3), t_final=0.3, sample_rate=1000.0,
    ...              tau_ext=push, blocks={"r": observer})
    >>> (r.signals["r"][-1].round(1) + 0.0).tolist()  # after 0.2 s = 10 time constants
    [0.0, 2.0, 0.0]
    """

    def __init__(self, model, gain, friction: str = "model") -> None:
        self.model = check_arm(model, "model")
        self.gain = per_joint("gain", gain, "K_I in 1/s")
        self.friction = _friction_mode(friction)

    def start(self, t0: float, state: RobotState, period: float | None):
        r"""Memory and output at the first sample: :math:`\hat p_0 = p_0`, :math:`r_0 = 0`.

        In sampled mode the memory is ``(T, p_hat, beta, r)``; in continuous mode
        (``period=None``) it is the continuous state :math:`\hat p`, shape (3,).
        A sample period with :math:`K_I T \ge 2` is refused.
        """
        p0 = self._momentum(state)
        if period is None:
            return p0, np.zeros(3)
        period = positive("period", period, "s")
        worst = float(self.gain.max()) * period
        if worst >= 2.0:
            raise ValueError(f"gain K_I = {self.gain.max():g} 1/s at the sample period "
                             f"T = {period:g} s gives K_I T = {worst:.3g}: the discrete observer "
                             f"is unstable for K_I T >= 2 (and overshoots for K_I T > 1); use "
                             f"K_I <= {1.0 / period:g} 1/s or a higher sample rate")
        return (period, p0, self._known(state), np.zeros(3)), np.zeros(3)

    def update(self, t: float, state: RobotState, tau: np.ndarray, memory):
        """One sample: integrate the momentum estimate over the last interval; ``(memory, r)``."""
        period, p_hat, beta, r = memory
        p_hat = p_hat + period * (tau + beta + r)
        r = self.gain * (self._momentum(state) - p_hat)
        return (period, p_hat, self._known(state), r), r

    def derivative(self, t: float, state: RobotState, tau: np.ndarray,
                   p_hat: np.ndarray) -> np.ndarray:
        r""":math:`\dot{\hat p} = \tau + \beta + K_I (p - \hat p)` (continuous mode)."""
        return tau + self._known(state) + self.output(t, state, p_hat)

    def output(self, t: float, state: RobotState, p_hat: np.ndarray) -> np.ndarray:
        r"""The residual :math:`r = K_I (p - \hat p)` in N m (continuous mode)."""
        return self.gain * (self._momentum(state) - p_hat)

    def _momentum(self, state: RobotState) -> np.ndarray:
        M = state.M if state.arm is self.model else self.model.mass_matrix(state.q)
        return M @ state.dq

    def _known(self, state: RobotState) -> np.ndarray:
        r""":math:`C^T \dot q - g (+ \tau_f)` at a measured state.

        On the state's own model, ``M``, ``C`` and ``g`` are the state's, computed
        once for every block and controller that uses them at this sample.
        """
        m, q, dq = self.model, state.q, state.dq
        if state.arm is m:
            C, g = state.C, state.g
        else:
            C, g = m.coriolis_matrix(q, dq), m.gravity(q)
        beta = C.T @ dq - g
        if self.friction == "model":
            beta = beta + m.friction_torque(dq)
        return beta

    def __repr__(self) -> str:
        return f"MomentumObserver(gain={self.gain.tolist()}, friction={self.friction!r})"


def torque_from_measurements(model, t, q, dq, tau, friction: str = "model") -> np.ndarray:
    r"""Naive external-torque estimate from measurements, eq. (18a) (Problem 2.7.2).

    .. math:: \hat\tau_{ext} = M(q)\ddot q + C(q, \dot q)\dot q + g(q) - \tau - \tau_f(\dot q)

    with :math:`\ddot q` from the measured velocities by central differences
    (:func:`numpy.gradient`, one-sided at the ends). Each difference divides the
    velocity noise by the sample spacing: with noise of standard deviation
    :math:`\sigma` on :math:`\dot q` at period :math:`T` the acceleration has noise
    of about :math:`\sigma / (\sqrt 2\, T)`, so the estimate is useless at 1 kHz
    for any realistic sensor noise.

    Parameters
    ----------
    model : Arm
    t : array_like, shape (N,)
        Sample times in s, increasing.
    q, dq : array_like, shape (N, 3)
        Measured joint angles (rad) and velocities (rad/s).
    tau : array_like, shape (N, 3)
        Commanded joint torques in N m.
    friction : {"model", "ignore"}
        Whether to subtract the modelled friction torque.

    Returns
    -------
    tau_ext : ndarray, shape (N, 3)
        In N m.
    """
    model = check_arm(model, "model")
    t, q, dq, tau = _series(t, q=q, dq=dq, tau=tau)
    friction = _friction_mode(friction)
    ddq = np.gradient(dq, t, axis=0)
    estimate = model.inverse_dynamics(q, dq, ddq) - tau
    if friction == "ignore":  # inverse_dynamics includes the modelled friction; take it out
        estimate = estimate + model.friction_torque(dq)
    return estimate


def torque_from_trajectory(model, q_d, dq_d, ddq_d, tau, friction: str = "model") -> np.ndarray:
    r"""Naive external-torque estimate from the desired trajectory, eq. (18b) (Problem 2.7.2).

    .. math:: \hat\tau_{ext} = M(q_d)\ddot q_d + C(q_d, \dot q_d)\dot q_d + g(q_d) - \tau
        - \tau_f(\dot q_d)

    No differentiation of measurements: the desired motion is known exactly.
    The price is that the estimate does not look at the arm at all: it equals the
    external torque only while the arm follows the trajectory exactly. A
    tracking error (from a too soft controller, a model error, or the collision
    itself, which pushes the arm off its path) appears as a false torque, and
    the torque the controller raises against a collision is attributed to the
    trajectory.

    Parameters
    ----------
    model : Arm
    q_d, dq_d, ddq_d : array_like, shape (N, 3)
        Desired joint angles, velocities and accelerations (rad, rad/s, rad/s^2).
    tau : array_like, shape (N, 3)
        Commanded joint torques in N m.
    friction : {"model", "ignore"}

    Returns
    -------
    tau_ext : ndarray, shape (N, 3)
        In N m.
    """
    model = check_arm(model, "model")
    q_d = finite_array("q_d", q_d, last=3, what="joint angles in rad")
    dq_d = finite_array("dq_d", dq_d, last=3, what="joint velocities in rad/s")
    ddq_d = finite_array("ddq_d", ddq_d, last=3, what="joint accelerations in rad/s^2")
    tau = finite_array("tau", tau, last=3, what="joint torques in N m")
    friction = _friction_mode(friction)
    estimate = model.inverse_dynamics(q_d, dq_d, ddq_d) - tau
    if friction == "ignore":  # inverse_dynamics includes the modelled friction; take it out
        estimate = estimate + model.friction_torque(dq_d)
    return estimate


def _friction_mode(friction) -> str:
    if friction not in FRICTION_MODES:
        raise ValueError(f"friction must be one of {FRICTION_MODES}, got {friction!r}")
    return friction


def _series(t, **arrays):
    """Checked sample times (N,) and arrays (N, 3) of the same length."""
    t = time_samples("t", t, increasing=True, minimum=2)
    return [t] + [series(name, value, 3, len(t)) for name, value in arrays.items()]
