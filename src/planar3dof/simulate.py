r"""Closed-loop simulation: the Dynamics block and the Controller block (lab Fig. 5a).

:func:`simulate` integrates

.. math::
    M(q)\ddot q + C(q, \dot q)\dot q + g(q) = \tau + \tau_f + \tau_{ext},
    \qquad \tau = \text{controller}(t, \text{state})

and returns a :class:`~planar3dof.result.SimulationResult` of arrays over time,
with a :class:`~planar3dof.result.SimStatus` saying how the run ended. Two modes:

* **continuous** (default): the controller is evaluated inside the
  right-hand side of the integrator, as an analogue controller would act: the
  default LSODA through ODEPACK's driver
  (:func:`~planar3dof.stepper.lsoda_segment`, the solver of ``solve_ivp``'s
  LSODA without its Python step loop), any other method through
  :func:`scipy.integrate.solve_ivp`. Blocks with a continuous state (:mod:`planar3dof.blocks`)
  are integrated with the plant.
* **sampled-data** (``sample_rate=...``): the controller runs at a fixed rate
  and its torque is held between samples (zero-order hold); it sees the state
  sampled at that rate, optionally with measurement noise drawn there from a
  seeded generator. Blocks (observers, detectors, filters, the IK block) run
  here, once per sample, before the controller. Between two samples the plant is
  integrated by an embedded Runge-Kutta pair, by default scipy's RK45 pair
  (Dormand-Prince 5(4)) with scipy's step-size control, written out on floats
  (:mod:`planar3dof.stepper`; written out for the arm's six states when no
  disturbance acts): the same results as one ``solve_ivp`` call per hold
  interval at a fraction of its fixed cost.

The loop owns the memory: a block's memory of a run lives in the run, never on
the block, so the same controller and blocks can be simulated again, or from
several threads at once, with the results of separate runs.

Who sees what: the controller and the blocks see states built on the online
``model`` (the plant unless another is given), measured with noise in
sampled-data mode; the disturbance, the integration and the logged energies
use the plant and the true state.

What a run costs: before it starts, :func:`simulate` estimates the size of the
arrays it would log (samples x values x 8 bytes) and refuses a run past
:data:`MAX_LOG_BYTES` (250 MB) with a ``ValueError`` that gives the size and the
ways out; ``progress=True`` shows how far a long run got on stderr (see
:func:`simulate`), as ``planar3dof run`` does for a single task on a terminal.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from .arm import Arm
from .blocks import declared_blocks, is_continuous
from .control.base import ControllerSum, switch_times
from .errors import SimulationFailed, SingularityError
from .result import SimStatus, SimulationResult
from .state import RobotState
from .stepper import StepFailure, dp45_held, dp45_interval, lsoda_segment
from .validation import (
    check_arm,
    check_callable,
    check_flag,
    count,
    finite_array,
    joint_vector,
    positive,
    time_samples,
    torque,
)

__all__ = ["simulate", "simulate_cases", "SimulationResult", "SimStatus"]

LOG_RATE = 100.0  # Hz: default output grid of continuous simulations

#: Largest estimated size, in bytes, of the arrays a run logs that :func:`simulate` (and
#: :func:`simulate_cases`, summed over its cases) starts; a longer run is refused before it
#: starts. 250 MB: while a run goes, the loop keeps its samples as Python objects, which
#: measured about six times the final arrays (1.6 to 1.8 kB a sample against 288 bytes,
#: continuous and sampled-data mode), so the limit stands for about 1.5 GB of memory at the
#: peak, what a laptop with 8 GB can spare. It allows about 870 000 samples of a
#: two-part controller: 2.4 hours of simulated time at the default 100 Hz log of continuous
#: mode, 14 minutes at a sample rate of 1 kHz; the course's longest run logs about 10 000.
#: A run with the memory for more passes ``max_log_bytes=`` to :func:`simulate`.
MAX_LOG_BYTES = 250e6
#: Environment variable read when ``simulate(progress=None)``: ``1`` shows the progress line
#: (as ``progress=True``), anything else or unset shows none. ``planar3dof run`` sets it.
PROGRESS_ENV = "PLANAR3DOF_PROGRESS"
PROGRESS_DELAY = 2.0  # s of wall time after which progress=True shows its line
PROGRESS_INTERVAL = 0.25  # s of wall time at least between two progress reports
_PLAIN_INTERVAL = 10.0  # s between two progress lines on a stream that is not a terminal
_CHECK_EVERY = 64  # samples, or right-hand side evaluations, between two looks at the clock

# solve_ivp options simulate passes on, by method; anything else is refused with its name
_STEP_OPTIONS = ("max_step", "first_step")
_METHOD_OPTIONS = {
    "RK45": _STEP_OPTIONS, "RK23": _STEP_OPTIONS, "DOP853": _STEP_OPTIONS,
    "Radau": (*_STEP_OPTIONS, "jac", "jac_sparsity"),
    "BDF": (*_STEP_OPTIONS, "jac", "jac_sparsity"),
    "LSODA": (*_STEP_OPTIONS, "min_step", "jac", "lband", "uband"),
}
_MIN_RTOL = 100.0 * np.finfo(float).eps  # no integrator meets a tighter relative tolerance
_SOLVER_OPTIONS = tuple(dict.fromkeys(o for opts in _METHOD_OPTIONS.values() for o in opts))


class _Stop(Exception):
    """Raised inside the loop to end a run early: the time, the status and the full message."""

    def __init__(self, t: float, status: SimStatus, message: str) -> None:
        super().__init__(message)
        self.t, self.status, self.message = t, status, message


class _Command(NamedTuple):
    """What the controller and the disturbance produced at one sample."""

    tau: np.ndarray
    parts: dict[str, np.ndarray]
    tau_ext: np.ndarray


class _Sample(NamedTuple):
    """One logged sample: the command and the blocks' outputs."""

    command: _Command
    signals: dict[str, np.ndarray]


class _Failure(NamedTuple):
    """Why a run ended early."""

    status: SimStatus
    message: str


def simulate(
    arm: Arm,
    controller: Callable,
    q0,
    dq0=None,
    t_final: float = 5.0,
    *,
    model: Arm | None = None,
    blocks: Mapping[str, object] | None = None,
    t_eval=None,
    tau_ext: Callable | None = None,
    sample_rate: float | None = None,
    noise_std=None,
    seed: int = 0,
    method: str | None = None,
    rtol: float = 1e-7,
    atol: float = 1e-9,
    max_speed: float = 100.0,
    progress: bool | Callable | None = None,
    max_log_bytes: float | None = None,
    **solver_options,
) -> SimulationResult:
    """Simulate the arm under a controller from ``(q0, dq0)`` for ``t_final`` seconds.

    Parameters
    ----------
    arm : Arm
        The plant: its dynamics are integrated.
    controller : callable ``(t, state) -> tau``
        Joint torques in N m from the time in s and a :class:`RobotState`.
        Sub-controllers are combined with :class:`~planar3dof.control.ControllerSum`;
        switching times of its parts (:class:`~planar3dof.control.Switched`,
        references that jump) are integration breakpoints. It keeps no
        memory: it reads the outputs of the blocks in ``state.signals``, and the
        blocks it declares in a ``blocks`` attribute (the IK controller's) are
        added to the run. It is a pure function of ``(t, state)``: in continuous
        mode it is also re-evaluated at the logged samples.
    q0 : array_like, shape (3,)
        Initial joint angles in rad.
    dq0 : array_like, shape (3,), optional
        Initial joint velocities in rad/s (zero by default).
    t_final : float
        Duration in s.
    model : Arm, optional
        The controller's online model: controllers and blocks see states
        built on it (Task 4: a model whose masses differ from the plant's).
        Default: the plant.
    blocks : dict of str to block, optional
        Blocks (see :mod:`planar3dof.blocks`): in sampled-data mode updated in
        this order at every sample before the controller; in continuous mode
        their continuous state is integrated with the plant (blocks with
        ``derivative`` and ``output`` only). Their outputs reach the controller
        in ``state.signals`` and are logged in ``SimulationResult.signals``.
    t_eval : array_like, optional
        Output times within ``[0, t_final]`` (continuous mode). Default: every
        10 ms. In sampled-data mode the output is at the sample times.
    tau_ext : callable ``(t, state) -> tau_ext``, optional
        External joint torque, given the *true* state on the plant (see
        :mod:`planar3dof.disturbances`: joint torques, TCP forces, forces on a
        link). Between the switches of a disturbance of that module that says it
        is zero there (``zero_during``: a pulse that does not act), the plant is
        integrated alone, without calling it.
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
        so it is not stiff); it runs on the built-in floating-point
        Dormand-Prince pair, any other method through ``solve_ivp``.
    rtol, atol : float
        Relative and absolute tolerances, with ``solve_ivp``'s meaning.
    max_speed : float
        Joint speed in rad/s above which the run counts as diverged and stops.
    progress : bool or callable ``(t, t_final)``, optional
        ``True``: a one-line progress indicator on stderr (the simulated time
        reached out of ``t_final``, the wall time so far and an estimate of the
        time left), shown once the run has taken :data:`PROGRESS_DELAY` (2 s) of
        wall time, so that short runs stay silent; on a terminal the line is
        rewritten in place at most every :data:`PROGRESS_INTERVAL` (0.25 s), on
        another stream one line is written every 10 s; it ends with a line saying
        how the run ended. A callable ``progress(t, t_final)`` is called instead,
        with the simulated time reached in s (never decreasing), at most every
        :data:`PROGRESS_INTERVAL` of wall time and once more when the run ends
        (then ``t == t_final`` if it completed). ``False``: nothing. ``None``
        (the default): nothing, unless the environment variable
        :data:`PROGRESS_ENV` (``PLANAR3DOF_PROGRESS``) is ``1``, as ``planar3dof
        run`` sets it for a single task on a terminal. The clock is read once
        every 64 samples or right-hand side evaluations, and not at all without
        progress.
    max_log_bytes : float, optional
        Largest estimated size in bytes of the logged arrays (see Raises) for
        which the run starts; default :data:`MAX_LOG_BYTES` (250 MB).
    **solver_options
        ``solve_ivp`` options of the chosen method: ``max_step`` and
        ``first_step`` for all; ``jac`` and ``jac_sparsity`` for Radau and BDF;
        ``min_step``, ``jac``, ``lband`` and ``uband`` for LSODA. Any other
        keyword, or one the method does not use, is refused with a
        ``ValueError`` naming it.

    Returns
    -------
    SimulationResult
        With a ``status`` other than :attr:`SimStatus.COMPLETED` (and
        ``success=False``) and an explanatory ``message`` if the run diverged,
        met a singularity (:class:`~planar3dof.SingularityError` raised by a
        controller or block) or the solver failed; the arrays then end where it
        stopped. In continuous mode a failure met in a segment
        (between switch times) is first retried with steps no longer than the
        output spacing: a long trial step that the solver would have rejected
        may have left the valid region although the solution never does.

    Raises
    ------
    ValueError
        For a bad argument, naming it; and before starting a run whose logged
        arrays would exceed :data:`MAX_LOG_BYTES` (250 MB): about
        ``samples x (30 + 3 per controller part + 3 per block) x 8`` bytes (the
        result's arrays, each block counted with three outputs), where
        ``samples`` is ``t_final * 100 + 1`` in continuous mode without
        ``t_eval``, ``len(t_eval)`` with it, and ``t_final * sample_rate + 1`` in
        sampled-data mode (which logs every sample). The message gives the size
        and the ways out: a shorter ``t_final``, fewer output times with
        ``t_eval`` (continuous mode), a lower ``sample_rate`` (sampled-data mode),
        or a larger ``max_log_bytes``.
    """
    check_arm(arm)
    model = arm if model is None else check_arm(model, "model")
    check_callable("controller", controller, "(t, state) -> tau")
    if tau_ext is not None:
        check_callable("tau_ext", tau_ext, "(t, state) -> tau_ext")
    unknown = sorted(set(solver_options) - set(_SOLVER_OPTIONS))
    if unknown:
        raise ValueError(f"simulate() got unknown keyword argument(s) {unknown}; its options are "
                         "model, blocks, t_eval, tau_ext, sample_rate, noise_std, seed, method, "
                         "rtol, atol, max_speed, progress, max_log_bytes and the solve_ivp "
                         f"options {list(_SOLVER_OPTIONS)}")
    method = method or ("LSODA" if sample_rate is None else "RK45")
    if method not in _METHOD_OPTIONS:
        raise ValueError(f"method must be one of {list(_METHOD_OPTIONS)}, got {method!r}")
    unused = sorted(set(solver_options) - set(_METHOD_OPTIONS[method]))
    if unused:
        raise ValueError(f"method {method!r} does not use the option(s) {unused}; it takes "
                         f"{list(_METHOD_OPTIONS[method])}")
    q0 = joint_vector("q0", q0)
    dq0 = np.zeros(3) if dq0 is None else joint_vector("dq0", dq0)
    t_final = positive("t_final", t_final, "s")
    max_speed = positive("max_speed", max_speed, "rad/s")
    rtol = positive("rtol", rtol)
    if rtol < _MIN_RTOL:
        raise ValueError(f"rtol must be at least {_MIN_RTOL:.3g} (100 times the resolution of "
                         f"a float, as solve_ivp demands), got {rtol:g}")
    atol = positive("atol", atol)
    blocks = _blocks(blocks, controller, sample_rate)
    target = _progress_target(progress)
    limit = _log_limit(max_log_bytes)
    values = _logged_values(controller, blocks)
    switches = _switch_times(controller, tau_ext, t_final)
    run = _Run(arm, model, controller, tau_ext, blocks, max_speed, method,
               dict(rtol=rtol, atol=atol, **solver_options))
    y0 = np.concatenate([q0, dq0])
    if sample_rate is None:
        if noise_std is not None:
            raise ValueError("noise_std needs sample_rate: noise is drawn at the sample times")
        t_out = None if t_eval is None else _output_times(t_eval, t_final)
        samples = _continuous_samples(t_final) if t_out is None else t_out.size
        _check_log_size("simulate()", samples, values, limit, sampled=False)
        if t_out is None:
            t_out = _output_times(t_eval, t_final)
        return run.reported(target, t_final, run.continuous, y0, t_final, t_out, switches)
    sample_rate = positive("sample_rate", sample_rate, "Hz")
    if t_eval is not None:
        raise ValueError("t_eval is not used with sample_rate: the output is at the samples")
    sigma_q, sigma_dq = _noise(noise_std)
    _check_log_size("simulate()", _sampled_samples(t_final, sample_rate), values, limit,
                    sampled=True)
    return run.reported(target, t_final, run.sampled, y0, t_final, sample_rate, switches,
                        sigma_q, sigma_dq,
                        np.random.default_rng(count("seed", seed, minimum=0)))


def simulate_cases(arm: Arm, controllers: Mapping, q0, dq0=None, t_final: float = 5.0, *,
                   check: bool = True, progress: bool | Callable | None = None,
                   **options) -> dict:
    """Simulate several controllers from the same start, one :func:`simulate` run per case.

    For a study of gains or variants: every case starts at ``(q0, dq0)`` and runs
    for ``t_final`` with the same ``options``; only the controller differs.

    Parameters
    ----------
    arm : Arm
        The plant.
    controllers : mapping of case -> callable ``(t, state) -> tau``
        The controllers by case name (any hashable key: a name, a gain, a damping
        factor), simulated in the mapping's order.
    q0, dq0, t_final
        As in :func:`simulate`, the same for every case.
    check : bool, default True
        Raise :class:`~planar3dof.errors.SimulationFailed` (a ``RuntimeError``)
        naming the case and saying why, at the first run
        that does not succeed (``False``: return it as it ended, e.g. to report
        a run that stopped at a singularity).
    progress : bool or callable ``(t, t_final)``, optional
        As in :func:`simulate`, for the whole study: one line for all the cases
        (``True``), or ``progress(t, t_final)`` called with the simulated time
        summed over the cases so far, ``i * t_final + t`` during case ``i``
        (counted from 0), out of ``len(controllers) * t_final``.
    **options
        Any other keyword argument of :func:`simulate` (``t_eval``, ``rtol``,
        ``atol``, ``tau_ext``, ``sample_rate``, ``max_log_bytes``, ...), the same
        for every case.

    Returns
    -------
    dict of case -> SimulationResult
        In the order of ``controllers``.

    Raises
    ------
    ValueError
        For a bad argument; and before the first run if the logged arrays of all
        the cases together would exceed ``max_log_bytes`` (default
        :data:`MAX_LOG_BYTES`, see :func:`simulate`).

    Examples
    --------
    >>> from planar3dof import Arm
    >>> from planar3dof.control import JointPD, gravity_compensation, ControllerSum
    >>> cases = {kp: ControllerSum(pd=JointPD(kp, 5.0, [0.2, 0.1, 0.0]),
    ...                            gravity=gravity_compensation) for kp in (20.0, 80.0)}
    >>> runs = simulate_cases(Arm(), cases, [0.0, 0.0, 0.0], t_final=0.1)
    >>> list(runs)
    [20.0, 80.0]
    """
    if not hasattr(controllers, "items") or len(controllers) == 0:
        raise ValueError(f"controllers must be a non-empty mapping case -> controller, got "
                         f"{controllers!r}")
    check = check_flag("check", check)
    target = _progress_target(progress)
    _check_cases_size(controllers, t_final, options)
    line = _Line(f"simulate_cases ({len(controllers)} cases)") if target is True else None
    runs = {}
    try:
        for i, (case, controller) in enumerate(controllers.items()):
            share = False if target is None else _Share(line or target, i, len(controllers))
            runs[case] = simulate(arm, controller, q0, dq0, t_final, progress=share, **options)
            if check and not runs[case].success:
                raise SimulationFailed(f"case {case!r}: {runs[case].message}", runs[case].status)
    except BaseException:
        if line is not None:
            line.finish("stopped")
        raise
    if line is not None:
        done = sum(r.success for r in runs.values())
        line.finish(f"{done} of {len(runs)} cases completed")
    return runs


def _check_cases_size(controllers: Mapping, t_final, options: dict) -> None:
    """Refuse a study whose logged arrays, summed over the cases, exceed the limit."""
    t_final = positive("t_final", t_final, "s")
    limit = _log_limit(options.get("max_log_bytes"))
    rate, t_eval = options.get("sample_rate"), options.get("t_eval")
    if rate is not None:
        samples = _sampled_samples(t_final, positive("sample_rate", rate, "Hz"))
    elif t_eval is not None:
        samples = _output_times(t_eval, t_final).size
    else:
        samples = _continuous_samples(t_final)
    values = sum(_logged_values(c, _blocks(options.get("blocks"), c, rate))
                 for c in controllers.values())
    _check_log_size("simulate_cases()", samples, values, limit, sampled=rate is not None,
                    cases=len(controllers))


class _Run:
    """One simulation: right-hand side, segment integration and logging.

    A run is built for one call of :func:`simulate` and holds everything that
    changes during it: the blocks' memory, the evaluation count. The controller
    and the blocks are only called.
    """

    def __init__(self, plant, model, controller, tau_ext, blocks, max_speed, method, options):
        self.plant, self.model, self.controller = plant, model, controller
        self.tau_ext, self.blocks = tau_ext, blocks
        self.max_speed, self.method, self.options = max_speed, method, options
        self.nfev = 0
        self.slices: dict[str, slice] = {}  # continuous block states within y
        self.report: _Progress | None = None  # where the run says how far it got

    # -- the plant ------------------------------------------------------------------

    def _accelerations(self, t, y, tau, state=None):
        """``ddq`` of the plant (floats) for the torque ``tau`` (floats) at the true state ``y``.

        Only for runs with a disturbance, which sees the true state on the plant.
        """
        if state is None:
            state = RobotState._trusted(self.plant, np.array(y[:3]), np.array(y[3:6]), t)
        e = torque("tau_ext", self.tau_ext(t, state)).tolist()
        return self.plant.single_state_dynamics(*y[:6], tau[0] + e[0], tau[1] + e[1],
                                                tau[2] + e[2])

    def _disturbed(self, a: float, b: float) -> bool:
        """Whether a disturbance may act during ``[a, b)``: there is one, and it does not say
        it is zero throughout (``zero_during`` of :mod:`~planar3dof.disturbances`, of each
        part of a :class:`~planar3dof.control.ControllerSum` of them)."""
        tau_ext = self.tau_ext
        if tau_ext is None:
            return False
        parts = tau_ext.parts.values() if isinstance(tau_ext, ControllerSum) else (tau_ext,)
        return not all(hasattr(p, "zero_during") and p.zero_during(a, b) for p in parts)

    def _check(self, t: float, y: list[float]) -> None:
        """Stop the run if the state is not finite or a joint is faster than ``max_speed``."""
        if not math.isfinite(sum(y)):
            raise _diverged(t, "the state became NaN or infinite")
        if max(abs(y[3]), abs(y[4]), abs(y[5])) > self.max_speed:
            raise _diverged(t, f"a joint speed exceeded max_speed = {self.max_speed:g} rad/s")

    def _controlled(self, a: float, b: float):
        """Right-hand side on [a, b] with the controller in the loop (continuous mode).

        Controller and disturbance see times up to just below ``b``: a switch at
        ``b`` belongs to the next segment, so the right-hand side stays smooth here.
        """
        if self.blocks:
            return self._watched(self._controlled_with_blocks(a, b))
        t_hold = math.nextafter(b, a)
        model, controller, check = self.model, self.controller, self._check
        fd = self.plant.single_state_dynamics
        disturbed = self._disturbed(a, b)
        same = model is self.plant
        isfinite, ndarray = math.isfinite, np.ndarray
        max_speed = self.max_speed

        def rhs(t, y):
            yl = y.tolist()
            if not isfinite(sum(yl)) or max(abs(yl[3]), abs(yl[4]), abs(yl[5])) > max_speed:
                check(t, yl)
            if t > t_hold:
                t = t_hold
            state = RobotState._trusted(model, y[:3], y[3:], t)
            try:
                tau = controller(t, state)
            except SingularityError as err:
                raise _singular(t, err) from None
            if type(tau) is not ndarray or tau.shape != (3,):
                tau = torque("the controller", tau)
            tau = tau.tolist()
            if disturbed:
                a = self._accelerations(t, yl, tau, state if same else None)
            else:
                a = fd(*yl, *tau)
            return yl[3], yl[4], yl[5], a[0], a[1], a[2]

        return self._watched(rhs)

    def _watched(self, rhs):
        """``rhs``, telling the run's progress its time every ``_CHECK_EVERY`` evaluations
        (``rhs`` itself without progress: nothing is added to the evaluations then)."""
        report = self.report
        if report is None:
            return rhs
        count = 0

        def watched(t, y):
            nonlocal count
            count += 1
            if count >= _CHECK_EVERY:
                count = 0
                report.at(t)
            return rhs(t, y)

        return watched

    def reported(self, target, t_final: float, mode: Callable, *args) -> SimulationResult:
        """The run ``mode(*args)`` (:meth:`continuous` or :meth:`sampled`), telling
        ``target`` how far it got: ``None`` (nothing), ``True`` (the line on stderr) or a
        callable ``target(t, t_final)`` (see the ``progress`` option of :func:`simulate`)."""
        if target is None:
            return mode(*args)
        line = _Line("simulate") if target is True else None
        self.report = report = _Progress(target if line is None else line, t_final)
        try:
            result = mode(*args)
        except BaseException:
            if line is not None:
                line.finish("stopped by an error")
            raise
        report.end(t_final if result.success else float(result.t[-1]) if result.t.size else 0.0)
        if line is not None:
            line.finish("completed" if result.success else
                        f"stopped ({result.status.name.lower().replace('_', ' ')})")
        return result

    def _controlled_with_blocks(self, a: float, b: float):
        """Right-hand side of plant and continuous blocks, ``y = [q, dq, x_1, x_2, ...]``."""
        t_hold = math.nextafter(b, a)
        disturbed = self._disturbed(a, b)

        def rhs(t, y):
            yl = y.tolist()
            self._check(t, yl)
            t = min(t, t_hold)
            state = self._continuous_state(t, y)
            try:
                tau = torque("the controller", self.controller(t, state))
                rates = [_vector(f"block {name!r}", "derivative()",
                                 block.derivative(t, state, tau, y[self.slices[name]]),
                                 self.slices[name])
                         for name, block in self.blocks.items()]
            except SingularityError as err:
                raise _singular(t, err) from None
            tau = tau.tolist()
            if disturbed:
                acc = self._accelerations(t, yl, tau, state if self.model is self.plant else None)
            else:
                acc = self.plant.single_state_dynamics(*yl[:6], *tau)
            return np.concatenate([yl[3:6], acc, *rates])

        return rhs

    def _continuous_state(self, t: float, y: np.ndarray) -> RobotState:
        """The controller's state at ``y``, with the continuous blocks' outputs as signals."""
        signals: dict[str, np.ndarray] = {}
        state = RobotState._trusted(self.model, y[:3], y[3:6], t, signals)
        for name, block in self.blocks.items():
            signals[name] = _output(name, block.output(t, state, y[self.slices[name]]))
        return state

    def _held(self, held: list[float], b: float, disturbed: bool):
        """Right-hand side for a torque held constant until ``b`` (sampled-data mode), with
        the disturbance if it may act on the interval (:meth:`_disturbed`)."""
        t_hold = math.nextafter(b, -math.inf)
        fd = self.plant.single_state_dynamics
        t1, t2, t3 = held
        isfinite = math.isfinite

        if disturbed:
            def rhs(t, y):
                if not isfinite(sum(y)):
                    raise _diverged(t, "the state became NaN or infinite")
                a = self._accelerations(min(t, t_hold), y, held)
                return [y[3], y[4], y[5], a[0], a[1], a[2]]
        else:
            def rhs(t, y):
                if not isfinite(sum(y)):
                    raise _diverged(t, "the state became NaN or infinite")
                a = fd(*y, t1, t2, t3)
                return [y[3], y[4], y[5], a[0], a[1], a[2]]

        return rhs

    # -- integration ----------------------------------------------------------------

    def _solve_ivp(self, rhs, a, b, y, t_out, first_step=False, max_step=math.inf):
        """Integrate over [a, b] with the run's method; returns (times, states).

        LSODA runs through :func:`~planar3dof.stepper.lsoda_segment` (the solver of
        ``solve_ivp``'s LSODA, without its Python step loop), the other methods
        through ``solve_ivp``.
        """
        options = self.options
        if first_step:  # one step per hold interval to start with, as the built-in pair
            options = {**options, "first_step": min(options.get("first_step", math.inf), b - a)}
        if max_step < options.get("max_step", math.inf):
            options = {**options, "max_step": max_step}
        if self.method == "LSODA":
            times = t_out if t_out[0] == a else np.concatenate(([a], t_out))
            try:
                states, nfev = lsoda_segment(rhs, times, y, **options)
            except StepFailure as failure:
                raise _Stop(failure.t, SimStatus.SOLVER_FAILED,
                            f"the integrator failed after t = {failure.t:.4g} s: "
                            f"{failure.reason}") from None
            self.nfev += nfev
            return times, states
        sol = solve_ivp(rhs, (a, b), y, method=self.method, t_eval=t_out, **options)
        self.nfev += sol.nfev
        if sol.status < 0:
            t_fail = float(sol.t[-1]) if sol.t.size else a
            raise _Stop(t_fail, SimStatus.SOLVER_FAILED,
                        f"the integrator failed after t = {t_fail:.4g} s: {sol.message}")
        return sol.t, np.asarray(sol.y, dtype=float).reshape(len(y), -1).T

    def continuous(self, y0, t_final, t_out, switches):
        try:
            y0 = self._start_continuous(y0)
            self._command(0.0, self._continuous_state(0.0, y0), None)  # a wrong shape fails early
        except _Stop as stop:
            return self._result(np.empty(0), np.empty((0, 6)), np.empty((0, 6)), [],
                                _Failure(stop.status, stop.message), None)
        ts, ys, failure = [], [], None
        breaks = [0.0, *switches, t_final]
        y = y0
        for a, b in zip(breaks[:-1], breaks[1:]):
            out = t_out[(t_out >= a) & (t_out <= b)]
            grid = np.unique(np.append(out, b))
            try:
                t, states = self._solve_ivp(self._controlled(a, b), a, b, y, grid)
            except _Stop:
                # The failure may lie in a stage of a trial step that the solver would
                # have rejected (a step grown long while the arm was at rest, tried
                # into a fast motion): retry with steps no longer than the outputs'.
                cautious = _cautious_step(a, b, out)
                try:
                    t, states = self._solve_ivp(self._controlled(a, b), a, b, y, grid,
                                                max_step=cautious)
                except _Stop as stop:
                    failure, t, states = self._before(stop, a, y, grid, cautious)
            keep = np.isin(t, out)
            ts.append(t[keep])
            ys.append(states[keep].reshape(-1, len(y0)))
            if failure is not None:
                break
            y = states[-1]
        t, first = np.unique(np.concatenate(ts), return_index=True)
        states = np.concatenate(ys)[first]
        logged = []
        report, count = self.report, len(t)
        if report is not None and count:
            report.reached(float(t[-1]))
        for tk, yk in zip(t, states):
            if report is not None and not len(logged) % _CHECK_EVERY:
                report.logging(len(logged), count)
            state = self._continuous_state(tk, yk)
            try:
                logged.append(_Sample(self._command(tk, state, None), dict(state.signals)))
            except _Stop as stop:
                failure = failure or _Failure(stop.status, stop.message)
                break
        states = states[: len(logged), :6]
        return self._result(t[: len(logged)], states, states, logged, failure, None)

    def _start_continuous(self, y0: np.ndarray) -> np.ndarray:
        """Start the continuous blocks at ``t = 0``; the initial ``[q, dq, x_1, ...]``."""
        parts, end = [y0], 6
        state = RobotState._trusted(self.model, y0[:3], y0[3:], 0.0, {})
        for name, block in self.blocks.items():
            try:
                x0, y_out = block.start(0.0, state, None)
            except SingularityError as err:
                raise _singular(0.0, err) from None
            x0 = _vector(f"block {name!r}", "start()", x0)
            self.slices[name] = slice(end, end + x0.size)
            end += x0.size
            parts.append(x0)
            state.signals[name] = _output(name, y_out)
        return np.concatenate(parts)

    def _before(self, stop: _Stop, a: float, y, grid: np.ndarray, max_step: float):
        """What a continuous segment from ``a`` computed before it stopped at ``stop``.

        The failure showed at the evaluation time ``stop.t``, which the solver may
        have reached with a large trial step. Bisect over the output times to find
        the last one up to which the segment integrates without failing; return the
        earliest failure met, and the outputs up to that time.
        """
        good = (np.empty(0), np.empty((0, len(y))))
        candidates = grid[(grid > a) & (grid < stop.t)]
        while candidates.size:
            mid = candidates[(candidates.size - 1) // 2]
            try:
                good = self._solve_ivp(self._controlled(a, mid), a, mid, y,
                                       grid[grid <= mid], max_step=max_step)
                candidates = candidates[candidates > mid]
            except _Stop as again:
                stop = again if again.t < stop.t else stop
                candidates = candidates[(candidates < mid) & (candidates < stop.t)]
        return _Failure(stop.status, stop.message), good[0], good[1]

    def sampled(self, y0, t_final, rate, switches, sigma_q, sigma_dq, rng):
        n = int(math.floor(t_final * rate + 1e-9))
        times = np.arange(n + 1) / rate
        period = 1.0 / rate
        fast = self.method == "RK45"  # the built-in pair; other methods through solve_ivp
        options = self.options
        rtol, atol = options["rtol"], options["atol"]
        max_step = options.get("max_step", math.inf)
        first_step = options.get("first_step", math.inf)
        noisy = sigma_q is not None
        t_log, true_log, measured_log, logged = [], [], [], []
        failure = None
        memory: dict[str, Any] = {}
        y = y0.tolist()
        applied = np.zeros(3)
        report = self.report
        for k, t_k in enumerate(times.tolist()):
            if report is not None and not k % _CHECK_EVERY:
                report.at(t_k)
            q, dq = np.array(y[:3]), np.array(y[3:])
            if noisy:
                q = q + sigma_q * rng.standard_normal(3)
                dq = dq + sigma_dq * rng.standard_normal(3)
            signals: dict[str, np.ndarray] = {}
            measured = RobotState._trusted(self.model, q, dq, t_k, signals)
            try:
                for name, block in self.blocks.items():
                    if k == 0:
                        memory[name], out = block.start(t_k, measured, period)
                    else:
                        memory[name], out = block.update(t_k, measured, applied, memory[name])
                    signals[name] = _output(name, out)
                command = self._command(t_k, measured, y)
            except _Stop as stop:
                failure = _Failure(stop.status, stop.message)
                break
            except SingularityError as err:  # raised by a block
                stop = _singular(t_k, err)
                failure = _Failure(stop.status, stop.message)
                break
            t_log.append(t_k)
            true_log.append(y)
            measured_log.append(np.concatenate((q, dq)) if noisy else y)
            logged.append(_Sample(command, dict(signals)))
            if k == n:
                break
            applied = command.tau
            held = applied.tolist()
            t_next = float(times[k + 1])
            inner = [s for s in switches if t_k < s < t_next] if switches else []
            try:
                for a, b in zip([t_k, *inner], [*inner, t_next]):
                    if fast:
                        y, nfev = self._dp45(held, a, b, y, min(first_step, b - a), rtol, atol,
                                             max_step)
                        self.nfev += nfev
                    else:
                        rhs = self._held(held, b, self._disturbed(a, b))
                        _, states = self._solve_ivp(lambda t, u, rhs=rhs: rhs(t, u.tolist()), a,
                                                    b, np.array(y), np.array([b]),
                                                    first_step=True)
                        y = states[-1].tolist()
                        self._check(b, y)
            except _Stop as stop:
                failure = _Failure(stop.status, stop.message)
                break
        return self._result(np.array(t_log), np.array(true_log).reshape(-1, 6),
                            np.array(measured_log).reshape(-1, 6), logged, failure, rate)

    def _dp45(self, held, a, b, y, h, rtol, atol, max_step):
        """One hold interval of the built-in pair, with its failures as the run's stops:
        :func:`~planar3dof.stepper.dp45_held` on the plant's dynamics, or
        :func:`~planar3dof.stepper.dp45_interval` when a disturbance may act."""
        try:
            if not self._disturbed(a, b):
                return dp45_held(self.plant.single_state_dynamics, held, a, b, y, h, rtol, atol,
                                 max_step, self._check)
            return dp45_interval(self._held(held, b, True), a, b, y, h, rtol, atol, max_step,
                                 self._check)
        except StepFailure as failure:
            if failure.diverged:
                raise _diverged(failure.t, failure.reason) from None
            raise _Stop(failure.t, SimStatus.SOLVER_FAILED,
                        f"the integrator failed after t = {failure.t:.4g} s: "
                        f"{failure.reason}") from None

    # -- logging ----------------------------------------------------------------------

    def _command(self, t, measured, y_true) -> _Command:
        """The command at one sample: the controller sees the measured state, the
        disturbance the true one (``y_true``, or the measured state if ``None``)."""
        controller = self.controller
        try:
            if isinstance(controller, ControllerSum):  # checks the shape of each part
                parts = controller.torques(t, measured)
            elif hasattr(controller, "torques"):
                parts = {name: torque(f"controller {name!r}", tau)
                         for name, tau in controller.torques(t, measured).items()}
            else:
                parts = {"controller": torque("the controller", controller(t, measured))}
        except SingularityError as err:
            raise _singular(t, err) from None
        tau = None
        for part in parts.values():
            tau = part if tau is None else tau + part
        if self.tau_ext is None:
            return _Command(tau, parts, np.zeros(3))
        if y_true is None and measured.arm is self.plant:
            true = measured
        else:
            y = (np.concatenate((measured.q, measured.dq)) if y_true is None
                 else np.asarray(y_true))
            true = RobotState._trusted(self.plant, y[:3], y[3:], t)
        return _Command(tau, parts, torque("tau_ext", self.tau_ext(t, true)))

    def _result(self, t, states, measured, logged: list[_Sample], failure: _Failure | None,
                rate) -> SimulationResult:
        plant = self.plant
        if len(logged) == 0:
            empty = np.empty((0, 3))
            names = {name: np.empty((0, 0)) for name in self.blocks}
            status, message = failure or (SimStatus.NO_SAMPLES, "no samples")
            return SimulationResult(t, empty, empty, empty, empty, {}, empty, empty, empty,
                                    empty, empty, np.empty(0), np.empty(0), status,
                                    message, self.nfev, rate, names)
        q, dq = states[:, :3], states[:, 3:]
        kinetic = plant.kinetic_energy(q, dq)
        status, message = failure or (SimStatus.COMPLETED, f"completed {t[-1]:g} s")
        if status is SimStatus.DIVERGED:
            message += _divergence_diagnosis(kinetic)
        tau = np.array([s.command.tau for s in logged])
        parts = {name: np.array([s.command.parts[name] for s in logged])
                 for name in logged[0].command.parts}
        ext = np.array([s.command.tau_ext for s in logged])
        signals = {name: np.array([s.signals[name] for s in logged]) for name in self.blocks}
        J = plant.jacobian(q)
        return SimulationResult(
            t=t, q=q, dq=dq, ddq=plant.forward_dynamics(q, dq, tau, ext), tau=tau,
            tau_parts=parts, tau_ext=ext,
            x=plant.forward_kinematics(q), dx=(J @ dq[..., None])[..., 0],
            q_measured=measured[:, :3], dq_measured=measured[:, 3:],
            kinetic_energy=kinetic,
            potential_energy=plant.potential_energy(q),
            status=status, message=message,
            nfev=self.nfev, sample_rate=rate, signals=signals,
        )


# -- helpers --------------------------------------------------------------------------


def _output(name: str, value) -> np.ndarray:
    out = np.asarray(value, dtype=float)
    if out.ndim != 1:
        raise ValueError(f"block {name!r} returned an output of shape {out.shape}; expected a "
                         "1-D array of its outputs")
    return out


def _vector(who: str, what: str, value, where: slice | None = None) -> np.ndarray:
    """A block's continuous state or its derivative: a 1-D float array (of the state's size)."""
    x = np.asarray(value, dtype=float)
    size = None if where is None else where.stop - where.start
    if x.ndim != 1 or (size is not None and x.size != size):
        expected = "a 1-D array" if size is None else f"shape ({size},) like its state"
        raise ValueError(f"{who} returned shape {x.shape} from {what}; expected {expected}")
    return x


def _blocks(blocks, controller, sample_rate) -> dict:
    """The run's blocks: those the controller declares, then the given ones, checked."""
    if blocks is not None and not isinstance(blocks, Mapping):
        raise ValueError(f"blocks must be a dict of name to block, got {type(blocks).__name__}")
    found = declared_blocks(controller)
    for name, block in (blocks or {}).items():
        if name in found and found[name] is not block:
            raise ValueError(f"block name {name!r} is used by the controller for its own block; "
                             "choose another name")
        found[name] = block
    for name, block in found.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"block names must be non-empty strings, got {name!r}")
        if not callable(getattr(block, "start", None)):
            raise ValueError(f"block {name!r} has no start() method; a block needs "
                             "start(t0, state, period) and update(t, state, tau, memory), or "
                             "derivative() and output() in continuous mode (see "
                             "planar3dof.blocks)")
        if sample_rate is not None and not callable(getattr(block, "update", None)):
            raise ValueError(f"block {name!r} has no update() method, which sampled-data mode "
                             "calls at every sample: update(t, state, tau, memory) -> "
                             "(memory, output) (see planar3dof.blocks)")
        if sample_rate is None and not is_continuous(block):
            raise ValueError(f"block {name!r} runs once per sample and needs sample_rate=...; "
                             "in continuous mode a block needs derivative() and output() "
                             "(see planar3dof.blocks)")
    return found


def _cautious_step(a: float, b: float, out: np.ndarray) -> float:
    """Largest step for retrying a failed segment [a, b]: the output spacing, <= (b - a)/100."""
    spacing = float(np.median(np.diff(out))) if out.size > 1 else math.inf
    return min(spacing, (b - a) / 100.0)


def _diverged(t: float, reason: str) -> _Stop:
    return _Stop(t, SimStatus.DIVERGED, (
        f"diverged at t = {t:.4g} s: {reason}. Likely causes: a sign error in the "
        "controller (a spring or damper that pushes away instead of back), controller "
        "gains too high (for the sample rate, in sampled-data mode), or an integration "
        "step too large (lower max_step or rtol)."))


def _divergence_diagnosis(kinetic_energy: np.ndarray) -> str:
    """One sentence on how the kinetic energy grew before a divergence (empty if unclear).

    A spring or damper term that pushes away instead of back feeds energy in
    from the first samples on, so the kinetic energy rises steadily. Gains too high for the
    step or the sample rate, or a damper that feeds energy in, make it swing up
    and down with growing peaks.
    """
    energy = np.asarray(kinetic_energy, dtype=float)
    if len(energy) < 4 or not np.isfinite(energy).all() or energy[-1] <= 10.0 * energy[1]:
        return ""
    change = np.diff(energy)
    if np.mean(change >= 0.0) >= 0.9:
        return (" Here the kinetic energy rose steadily from the first samples on: that "
                "points to the sign error (a spring or damper term that pushes away instead "
                "of back).")
    peaks = np.flatnonzero((change[:-1] > 0.0) & (change[1:] <= 0.0)) + 1
    if len(peaks) >= 3 and energy[peaks[-1]] > 3.0 * energy[peaks[0]]:
        return (" Here the kinetic energy swung up and down with growing peaks: that points "
                "to gains too high for the step or sample rate, or a damper of the wrong sign.")
    return ""


def _singular(t: float, err: SingularityError) -> _Stop:
    return _Stop(t, SimStatus.SINGULAR, (
        f"stopped at t = {t:.4g} s at a singularity: {err}. The controller needs a "
        "task-space quantity that does not exist there."))


def _output_times(t_eval, t_final: float) -> np.ndarray:
    if t_eval is None:
        return np.linspace(0.0, t_final, int(round(t_final * LOG_RATE)) + 1)
    t = time_samples("t_eval", t_eval, increasing=True)
    if t[0] < 0.0 or t[-1] > t_final:
        raise ValueError(f"t_eval must lie within [0, t_final] = [0, {t_final}]")
    return t


def _switch_times(controller, tau_ext, t_final: float) -> list[float]:
    times = set(switch_times(controller)) | set(switch_times(tau_ext))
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
        s = finite_array(name, s)
        try:
            s = np.broadcast_to(s, (3,)).copy()
        except ValueError:
            raise ValueError(f"{name} must be a number or 3 numbers, got shape {s.shape}") from None
        if np.any(s < 0):
            raise ValueError(f"{name} must be non-negative and finite, got {s.tolist()}")
        out.append(s)
    return tuple(out)


# -- what a run costs: the size of its log, its progress -----------------------------------


def _log_limit(max_log_bytes) -> float:
    """The run's limit on the logged size in bytes: ``max_log_bytes`` or :data:`MAX_LOG_BYTES`."""
    if max_log_bytes is None:
        return MAX_LOG_BYTES
    return positive("max_log_bytes", max_log_bytes, "bytes")


def _logged_values(controller, blocks: Mapping) -> int:
    """Values the result holds per sample: ``t`` and the two energies; ``q``, ``dq``, ``ddq``,
    ``tau``, ``tau_ext``, ``x``, ``dx``, ``q_measured`` and ``dq_measured`` (3 each); 3 per
    controller part (a :class:`ControllerSum`'s parts, else one) and 3 per block (its output
    size is known only once it has started)."""
    parts = len(controller.parts) if isinstance(controller, ControllerSum) else 1
    return 3 + 9 * 3 + 3 * parts + 3 * len(blocks)


def _continuous_samples(t_final: float) -> int:
    """Samples of the default output grid of a continuous run (every ``1 / LOG_RATE`` s)."""
    return int(round(t_final * LOG_RATE)) + 1


def _sampled_samples(t_final: float, rate: float) -> int:
    """Samples of a sampled-data run: ``t = 0, 1/rate, ...`` up to ``t_final``."""
    return int(math.floor(t_final * rate + 1e-9)) + 1


def _check_log_size(who: str, samples: int, values: int, limit: float, *, sampled: bool,
                    cases: int = 1) -> None:
    """``ValueError`` if ``samples`` (per case) of ``values`` floats (summed over the cases)
    exceed ``limit`` bytes, with the size and the ways out."""
    size = float(samples) * values * 8.0
    if size <= limit:
        return
    each = f" in each of {cases} cases" if cases > 1 else ""
    if sampled:
        ways = ("a shorter t_final, or a lower sample_rate: sampled-data mode logs every "
                "sample and has no log rate of its own (t_eval, the output times, is for "
                "continuous mode)")
    else:
        ways = (f"a shorter t_final, or fewer output times with t_eval (by default a sample "
                f"every {1e3 / LOG_RATE:g} ms; t_eval=np.linspace(0.0, t_final, 10001) logs "
                f"10001)")
    raise ValueError(f"{who} would log {samples:.3g} samples{each}, {values} values of 8 "
                     f"bytes per sample{' over the cases' if cases > 1 else ''}: about "
                     f"{_bytes(size)} of result arrays (and several times that in memory "
                     f"while it runs), more than the limit of {_bytes(limit)}. Ways out: "
                     f"{ways}; or, with the memory for it, a larger max_log_bytes "
                     f"(default {_bytes(MAX_LOG_BYTES)})")


def _bytes(size: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size:.0f} bytes"


def _progress_target(progress):
    """``None`` (no progress), ``True`` (the line on stderr) or the callable ``progress``."""
    if progress is None:
        return True if os.environ.get(PROGRESS_ENV, "").strip() == "1" else None
    if isinstance(progress, (bool, np.bool_)):
        return True if progress else None
    if not callable(progress) or isinstance(progress, type):
        raise ValueError(f"progress must be True, False, None or a callable progress(t, "
                         f"t_final), got {progress!r:.80}")
    return progress


class _Progress:
    """How far a run got, told to ``target(t, t_final)`` at most every
    :data:`PROGRESS_INTERVAL` s of wall time; ``t`` never decreases."""

    def __init__(self, target: Callable, t_final: float) -> None:
        self.target, self.t_final, self.t = target, t_final, 0.0
        self.due = time.perf_counter() + PROGRESS_INTERVAL

    def _due(self) -> bool:
        now = time.perf_counter()
        if now < self.due:
            return False
        self.due = now + PROGRESS_INTERVAL
        return True

    def at(self, t: float) -> None:
        """The run reached the time ``t`` (s)."""
        if t > self.t:
            self.t = min(t, self.t_final)
        if self._due():
            self.target(self.t, self.t_final)

    def reached(self, t: float) -> None:
        """The run reached ``t`` (s); reported with the next report."""
        self.t = max(self.t, min(t, self.t_final))

    def logging(self, k: int, n: int) -> None:
        """A continuous run logs its ``k``-th sample of ``n`` (shown by the line only)."""
        if isinstance(self.target, (_Line, _Share)) and self._due():
            self.target.logging(self.t, self.t_final, k, n)

    def end(self, t: float) -> None:
        """The run ended at ``t``: the last report."""
        self.t = max(self.t, min(t, self.t_final))
        self.target(self.t, self.t_final)


class _Share:
    """Case ``i`` of ``n`` of :func:`simulate_cases`: its time as part of the study's,
    ``i * t_final + t`` out of ``n * t_final``."""

    def __init__(self, target: Callable, i: int, n: int) -> None:
        self.target, self.i, self.n = target, i, n

    def __call__(self, t: float, t_final: float) -> None:
        self.target(self.i * t_final + t, self.n * t_final)

    def logging(self, t: float, t_final: float, k: int, n: int) -> None:
        if isinstance(self.target, _Line):
            self.target.logging(self.i * t_final + t, self.n * t_final, k, n)


class _Line:
    """``progress=True``: one line on stderr, shown once :data:`PROGRESS_DELAY` s of wall time
    have passed; rewritten in place on a terminal, else one line every ``_PLAIN_INTERVAL`` s."""

    def __init__(self, label: str) -> None:
        self.label, self.stream = label, sys.stderr
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, OSError, ValueError):
            self.tty = False
        self.start = time.perf_counter()
        self.shown, self.width, self.plain_due = False, 0, 0.0
        self.t, self.t_final, self.note = 0.0, 1.0, ""

    def __call__(self, t: float, t_final: float) -> None:
        self.t, self.t_final, self.note = t, t_final, ""
        self._draw()

    def logging(self, t: float, t_final: float, k: int, n: int) -> None:
        self.t, self.t_final, self.note = t, t_final, f"logging sample {k} of {n}"
        self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self.start
        if elapsed < PROGRESS_DELAY:
            return
        if not self.tty:
            if self.shown and elapsed < self.plain_due:
                return
            self.plain_due = elapsed + _PLAIN_INTERVAL
        fraction = self.t / self.t_final
        text = (f"{self.label}: t = {self.t:.4g} s of {self.t_final:.4g} s "
                f"({100.0 * fraction:.0f}%), {_duration(elapsed)} elapsed")
        if self.note:
            text += f", {self.note}"
        elif 0.0 < fraction < 1.0:
            text += f", about {_duration(elapsed * (1.0 - fraction) / fraction)} left"
        self._write(text)

    def _write(self, text: str, end: str = "") -> None:
        if self.tty:
            text, self.width = "\r" + text + " " * max(0, self.width - len(text)), len(text)
        else:
            end = "\n"
        try:
            self.stream.write(text + end)
            self.stream.flush()
        except (OSError, ValueError):  # a closed or broken stderr: no more progress
            self.tty, self.plain_due = False, math.inf
        self.shown = True

    def finish(self, how: str) -> None:
        """The last line, if the line was shown: how the run ended and what it cost."""
        if self.shown:
            self._write(f"{self.label}: {how}, t = {self.t:.4g} s of {self.t_final:.4g} s in "
                        f"{_duration(time.perf_counter() - self.start)}", "\n")


def _duration(seconds: float) -> str:
    """A wall time for people: ``0.4 s``, ``12 s``, ``3.5 min``, ``2.1 h``."""
    if seconds < 10.0:
        return f"{seconds:.1f} s"
    if seconds < 120.0:
        return f"{seconds:.0f} s"
    if seconds < 7200.0:
        return f"{seconds / 60.0:.1f} min"
    return f"{seconds / 3600.0:.1f} h"
