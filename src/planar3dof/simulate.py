r"""Closed-loop simulation: the Dynamics block and the Controller block (lab Fig. 5a).

:func:`simulate` integrates

.. math::
    M(q)\ddot q + C(q, \dot q)\dot q + g(q) = \tau + \tau_f + \tau_{ext},
    \qquad \tau = \text{controller}(t, \text{state})

with :func:`scipy.integrate.solve_ivp` and returns a :class:`SimulationResult`
of arrays over time. Two modes:

* **continuous** (default): the controller is evaluated inside the
  right-hand side, as an analogue controller would act;
* **sampled-data** (``sample_rate=...``): the controller runs at a fixed rate
  and its torque is held between samples (zero-order hold); it sees the state
  sampled at that rate, optionally with measurement noise drawn there from a
  seeded generator. The plant is integrated between the samples. Controllers
  with memory (observers, filters) need this mode: they are called exactly
  once per sample, in order.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ._arrays import checked
from .arm import Arm
from .state import RobotState

__all__ = ["simulate", "SimulationResult"]

LOG_RATE = 100.0  # Hz: default output grid of continuous simulations


@dataclass(frozen=True)
class SimulationResult:
    """Arrays over time of one simulation run (N samples).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times in s.
    q, dq, ddq : ndarray, shape (N, 3)
        True joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
    tau : ndarray, shape (N, 3)
        Joint torques the controller commanded at the sample times (N m);
        in sampled-data mode, the torque held from each sample on.
    tau_parts : dict of str to ndarray, shape (N, 3)
        Each sub-controller's share of ``tau`` (a :class:`ControllerSum`'s
        parts by name; otherwise one entry ``"controller"``).
    tau_ext : ndarray, shape (N, 3)
        External joint torque from the disturbance (N m); zeros without one.
    x, dx : ndarray, shape (N, 3)
        TCP pose ``[x, y, phi]`` (m, m, rad) and its velocity ``J dq``.
    q_measured, dq_measured : ndarray, shape (N, 3)
        The state the controller saw (with noise, in sampled-data mode).
    kinetic_energy, potential_energy : ndarray, shape (N,)
        In J; ``energy`` is their sum.
    success : bool
        False if the run stopped early (divergence, solver failure).
    message : str
        Why it stopped, with a hint when it failed.
    nfev : int
        Evaluations of the right-hand side (model + controller).
    sample_rate : float or None
        The controller rate in Hz, ``None`` for continuous simulations.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    tau_parts: dict[str, np.ndarray]
    tau_ext: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    q_measured: np.ndarray
    dq_measured: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    success: bool
    message: str
    nfev: int
    sample_rate: float | None = field(default=None)

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy ``kinetic_energy + potential_energy`` in J."""
        return self.kinetic_energy + self.potential_energy


class _Diverged(Exception):
    def __init__(self, t: float, reason: str) -> None:
        super().__init__(reason)
        self.t, self.reason = t, reason


def simulate(
    arm: Arm,
    controller: Callable,
    q0,
    dq0=None,
    t_final: float = 5.0,
    *,
    t_eval=None,
    tau_ext: Callable | None = None,
    sample_rate: float | None = None,
    noise_std=None,
    seed: int = 0,
    method: str | None = None,
    rtol: float = 1e-7,
    atol: float = 1e-9,
    max_speed: float = 100.0,
    **solver_options,
) -> SimulationResult:
    """Simulate the arm under a controller from ``(q0, dq0)`` for ``t_final`` seconds.

    Parameters
    ----------
    arm : Arm
        The plant (and the controller's online model, through the state).
    controller : callable ``(t, state) -> tau``
        Joint torques in N m from the time in s and a :class:`RobotState`.
        Sub-controllers are combined with :class:`~planar3dof.control.ControllerSum`;
        switching times of :class:`~planar3dof.control.Switched` parts are
        integration breakpoints. In continuous mode it must be a pure function
        of ``(t, state)``: it is also re-evaluated at the logged samples.
    q0 : array_like, shape (3,)
        Initial joint angles in rad.
    dq0 : array_like, shape (3,), optional
        Initial joint velocities in rad/s (zero by default).
    t_final : float
        Duration in s.
    t_eval : array_like, optional
        Output times within ``[0, t_final]`` (continuous mode). Default: every
        10 ms. In sampled-data mode the output is at the sample times.
    tau_ext : callable ``(t, state) -> tau_ext``, optional
        External joint torque, given the *true* state (see
        :mod:`planar3dof.disturbances`: joint torques, TCP forces, forces on a
        link).
    sample_rate : float, optional
        Controller rate in Hz; switches to sampled-data mode with zero-order hold.
    noise_std : (float or (3,), float or (3,)), optional
        Standard deviations of the measurement noise on ``q`` (rad) and ``dq``
        (rad/s), drawn once per sample (sampled-data mode only).
    seed : int
        Seed of the noise generator (runs are reproducible).
    method : str, optional
        ``solve_ivp`` method. Continuous default: LSODA, which switches to a
        stiff method when stiff gains demand it (PD control with ``Kp = 100``,
        ``Kd = 20`` costs it about a seventh of RK45's evaluations; see
        ``benchmarks/bench_sim.py``). Sampled-data default: RK45, started with
        one step per hold interval (between samples the plant has no feedback,
        so it is not stiff, and a step per interval keeps the per-call overhead
        of ``solve_ivp`` low).
    rtol, atol : float
        Tolerances passed to ``solve_ivp``.
    max_speed : float
        Joint speed in rad/s above which the run counts as diverged and stops.
    **solver_options
        Passed to ``solve_ivp`` (for instance ``max_step``).

    Returns
    -------
    SimulationResult
        With ``success=False`` and an explanatory ``message`` if the run diverged;
        the arrays then end where it stopped.
    """
    if not isinstance(arm, Arm):
        raise ValueError(f"arm must be an Arm, got {type(arm).__name__}")
    if not callable(controller):
        raise ValueError(f"controller must be callable (t, state) -> tau, got {controller!r}")
    if tau_ext is not None and not callable(tau_ext):
        raise ValueError(f"tau_ext must be callable (t, state) -> tau_ext, got {tau_ext!r}")
    q0 = _single("q0", q0)
    dq0 = np.zeros(3) if dq0 is None else _single("dq0", dq0)
    t_final = _positive("t_final", t_final)
    max_speed = _positive("max_speed", max_speed)
    switches = _switch_times(controller, tau_ext, t_final)
    options = dict(rtol=rtol, atol=atol, **solver_options)
    run = _Run(arm, controller, tau_ext, method or ("LSODA" if sample_rate is None else "RK45"),
               max_speed, options)
    y0 = np.concatenate([q0, dq0])
    if sample_rate is None:
        if noise_std is not None:
            raise ValueError("noise_std needs sample_rate: noise is drawn at the sample times")
        return run.continuous(y0, t_final, _output_times(t_eval, t_final), switches)
    sample_rate = _positive("sample_rate", sample_rate)
    if t_eval is not None:
        raise ValueError("t_eval is not used with sample_rate: the output is at the samples")
    sigma_q, sigma_dq = _noise(noise_std)
    return run.sampled(y0, t_final, sample_rate, switches, sigma_q, sigma_dq,
                       np.random.default_rng(seed))


class _Run:
    """One simulation: right-hand side, segment integration and logging."""

    def __init__(self, arm, controller, tau_ext, method, max_speed, options):
        self.arm, self.controller, self.tau_ext = arm, controller, tau_ext
        self.method, self.max_speed, self.options = method, max_speed, options
        self.nfev = 0

        def too_fast(t, y):
            _, _, _, a, b, c = y.tolist()
            return max_speed - max(abs(a), abs(b), abs(c))

        too_fast.terminal = True
        too_fast.direction = -1
        self.events = [too_fast]

    # -- integration ----------------------------------------------------------------

    def _integrate(self, rhs, a, b, y, t_out, first_step=False):
        """Integrate over [a, b]; returns (times, states, failure message or None)."""
        t_eval = np.unique(np.append(t_out, b))
        options = self.options
        if first_step and "first_step" not in options:
            options = {**options, "first_step": b - a}
        try:
            sol = solve_ivp(rhs, (a, b), y, method=self.method, t_eval=t_eval,
                            events=self.events, **options)
        except _Diverged as err:
            return np.empty(0), np.empty((0, 6)), _diverged_message(err.t, err.reason)
        self.nfev += sol.nfev
        states = np.asarray(sol.y, dtype=float).reshape(6, -1).T  # empty if stopped early
        if sol.status == 1:
            t_stop = float(sol.t_events[0][0])
            return sol.t, states, _diverged_message(
                t_stop, f"a joint speed exceeded max_speed = {self.max_speed:g} rad/s")
        if sol.status < 0:
            t_fail = sol.t[-1] if sol.t.size else a
            return sol.t, states, f"the integrator failed after t = {t_fail:.4g} s: {sol.message}"
        return sol.t, states, None

    def _plant(self, torque, a, b):
        """Right-hand side of the plant on the segment [a, b] for a torque law ``torque``.

        Controller and disturbance see times up to just below ``b``: a switch at
        ``b`` belongs to the next segment, so the right-hand side stays smooth here.
        """
        arm, tau_ext = self.arm, self.tau_ext
        t_hold = math.nextafter(b, a)

        def rhs(t, y):
            if not all(map(math.isfinite, y.tolist())):
                raise _Diverged(t, "the state became NaN or infinite")
            t = min(t, t_hold)
            q, dq = y[:3], y[3:]
            state = RobotState(arm, q, dq, t)
            ext = None if tau_ext is None else tau_ext(t, state)
            return np.concatenate((dq, arm.forward_dynamics(q, dq, torque(t, state), ext)))

        return rhs

    def continuous(self, y0, t_final, t_out, switches):
        start = RobotState(self.arm, y0[:3], y0[3:], 0.0)
        self._command(0.0, start, start)  # fail early on a controller's wrong output shape
        breaks = [0.0, *switches, t_final]
        ts, ys, failure = [], [], None
        y = y0
        for a, b in zip(breaks[:-1], breaks[1:]):
            rhs = self._plant(self.controller, a, b)
            out = t_out[(t_out >= a) & (t_out <= b)]
            t, states, failure = self._integrate(rhs, a, b, y, out)
            keep = np.isin(t, out)
            ts.append(t[keep])
            ys.append(states[keep])
            if failure is not None:
                break
            y = states[-1]
        t = np.concatenate(ts)
        t, first = np.unique(t, return_index=True)
        states = np.concatenate(ys)[first]
        q, dq = states[:, :3], states[:, 3:]
        states = (RobotState(self.arm, qk, dqk, tk) for tk, qk, dqk in zip(t, q, dq))
        logged = [self._command(state.t, state, state) for state in states]
        return self._result(t, q, dq, q, dq, logged, failure, None)

    def sampled(self, y0, t_final, rate, switches, sigma_q, sigma_dq, rng):
        n = int(math.floor(t_final * rate + 1e-9))
        times = np.arange(n + 1) / rate
        t_log, q_log, dq_log, qm_log, dqm_log, logged = [], [], [], [], [], []
        failure = None
        y = y0
        for k, t_k in enumerate(times):
            q, dq = y[:3].copy(), y[3:].copy()
            q_m = q + sigma_q * rng.standard_normal(3) if sigma_q is not None else q
            dq_m = dq + sigma_dq * rng.standard_normal(3) if sigma_dq is not None else dq
            command = self._command(t_k, RobotState(self.arm, q_m, dq_m, t_k),
                                    RobotState(self.arm, q, dq, t_k))
            for log, value in zip((t_log, q_log, dq_log, qm_log, dqm_log, logged),
                                  (t_k, q, dq, q_m, dq_m, command)):
                log.append(value)
            if k == n:
                break
            held = command[0]
            t_next = times[k + 1]
            inner = [s for s in switches if t_k < s < t_next]
            for a, b in zip([t_k, *inner], [*inner, t_next]):
                rhs = self._plant(lambda t, state, held=held: held, a, b)
                _, states, failure = self._integrate(rhs, a, b, y, np.empty(0),
                                                     first_step=True)
                if failure is not None:
                    break
                y = states[-1]
            if failure is not None:
                break
        return self._result(np.array(t_log), np.array(q_log), np.array(dq_log),
                            np.array(qm_log), np.array(dqm_log), logged, failure, rate)

    # -- logging ----------------------------------------------------------------------

    def _command(self, t, measured, true):
        """(tau, parts, tau_ext) at one sample: the controller sees the measured state,
        the disturbance the true one."""
        if hasattr(self.controller, "torques"):
            parts = self.controller.torques(t, measured)
        else:
            parts = {"controller": self.controller(t, measured)}
        parts = {name: _torque(name, tau) for name, tau in parts.items()}
        tau = sum(parts.values())
        ext = np.zeros(3) if self.tau_ext is None else _torque("tau_ext", self.tau_ext(t, true))
        return tau, parts, ext

    def _result(self, t, q, dq, q_m, dq_m, logged, failure, rate) -> SimulationResult:
        arm = self.arm
        if len(logged) == 0:
            empty = np.empty((0, 3))
            return SimulationResult(t, empty, empty, empty, empty, {}, empty, empty, empty,
                                    empty, empty, np.empty(0), np.empty(0), False,
                                    failure or "no samples", self.nfev, rate)
        tau = np.array([c[0] for c in logged])
        names = logged[0][1].keys()
        parts = {name: np.array([c[1][name] for c in logged]) for name in names}
        ext = np.array([c[2] for c in logged])
        ddq = arm.forward_dynamics(q, dq, tau, ext)
        J = arm.jacobian(q)
        return SimulationResult(
            t=t, q=q, dq=dq, ddq=ddq, tau=tau, tau_parts=parts, tau_ext=ext,
            x=arm.forward_kinematics(q), dx=(J @ dq[..., None])[..., 0],
            q_measured=q_m, dq_measured=dq_m,
            kinetic_energy=arm.kinetic_energy(q, dq), potential_energy=arm.potential_energy(q),
            success=failure is None,
            message=failure or f"completed {t[-1]:g} s",
            nfev=self.nfev, sample_rate=rate,
        )


def _diverged_message(t: float, reason: str) -> str:
    return (f"diverged at t = {t:.4g} s: {reason}. Likely causes: controller gains too high "
            "(for the sample rate, in sampled-data mode), or an integration step too large "
            "(lower max_step or rtol).")


def _torque(name: str, tau) -> np.ndarray:
    tau = np.asarray(tau, dtype=float)
    if tau.shape != (3,):
        raise ValueError(f"{name} returned shape {tau.shape}, expected joint torques of shape (3,)")
    return tau


def _single(name: str, value) -> np.ndarray:
    v = checked(name, value)
    if not isinstance(v, tuple):
        raise ValueError(f"{name} must have shape (3,), got shape {np.shape(value)}")
    return np.array(v)


def _positive(name: str, value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be positive and finite, got {value}")
    return value


def _output_times(t_eval, t_final: float) -> np.ndarray:
    if t_eval is None:
        return np.linspace(0.0, t_final, int(round(t_final * LOG_RATE)) + 1)
    t = np.asarray(t_eval, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise ValueError("t_eval must be a non-empty, strictly increasing 1-D array of times")
    if t[0] < 0.0 or t[-1] > t_final:
        raise ValueError(f"t_eval must lie within [0, t_final] = [0, {t_final}]")
    return t


def _switch_times(controller, tau_ext, t_final: float) -> list[float]:
    times = set(getattr(controller, "switch_times", ())) | set(getattr(tau_ext, "switch_times", ()))
    return sorted(s for s in times if 0.0 < s < t_final)


def _noise(noise_std):
    if noise_std is None:
        return None, None
    try:
        sigma_q, sigma_dq = noise_std
    except (TypeError, ValueError):
        raise ValueError("noise_std must be a pair (std of q in rad, std of dq in rad/s)") from None
    out = []
    for name, s in (("noise_std[0]", sigma_q), ("noise_std[1]", sigma_dq)):
        s = np.broadcast_to(np.asarray(s, dtype=float), (3,)).copy()
        if not np.isfinite(s).all() or np.any(s < 0):
            raise ValueError(f"{name} must be non-negative and finite, got {s.tolist()}")
        out.append(s)
    return tuple(out)
