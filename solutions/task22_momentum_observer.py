"""Task 22 - Momentum observer for external torques (lab 3.7).

The observer of Problems 2.7.3-2.7.5 is written here as a sampled block
(`MomentumObserverBlock`, run at 1 kHz by `planar3dof.simulate`, which keeps
the block's memory p_hat, beta and r from one sample to the next). It only
uses what a real controller has: the measured joint angles and velocities,
the torque it commanded over the last sample interval, and the model. It
never sees the true external torque.

Scenario: the arm follows a minimum-jerk move in joint space under a joint
PD with gravity compensation. During the move a short impact hits the TCP;
after the move, while the PD holds the arm, a sustained push acts on the
middle link. The simulation logs the true external joint torque, so the
residual r can be compared with it joint by joint. A second observer that
leaves the joint friction out of its model runs alongside, and a third run
applies a torque step to the resting arm to check the estimator dynamics.

What the figures and numbers show, and why:

* In free motion the residual stays close to zero although the arm moves
  fast and the torques are large: below 0.01 N m (``max_free_residual``)
  with commanded torques of up to 44 N m (``max_free_torque``). The observer
  integrates the known part of the momentum change, so inertia, Coriolis and
  gravity torques cancel. What is left is the integration error of one
  sample (of order T), which is why the bound shrinks with the sample period.
* Each residual follows its external torque like a first-order lag with time
  constant 1/K_I (``gain_K_I``), independently per joint: after a step, r
  reaches the fraction 1 - (1 - K_I T)^n of it after n samples, 64 % after
  one time constant of 20 samples (``step_fraction_after_time_constant``
  per joint, ``step_expected_after_time_constant`` from the formula; the
  whole step response deviates from it by up to 0.0003 N m,
  ``step_max_deviation``).
  A short impact is therefore seen smoothed and delayed, and its peak is
  underestimated when the impact is shorter than 1/K_I: the 30 ms impact
  peaks at 55 N m on joint 1 (``impact_peak_true``), the residual at 43 N m
  (``impact_peak_residual``).
* Under the sustained push r settles on the true external torque
  (``push_residual`` against ``push_torque``): the residual has no
  steady-state error, only the integration error of the slowly creeping arm
  (``push_steady_error``, below 0.001 N m). The push on link 2 leaves joint 3
  without torque.
* An observer whose model has no friction reports the friction torque as if
  it were an external torque (the problem of the lab's first scheme): in
  free motion its residual follows -K_f dq, to within 0.02 N m
  (``friction_residual_error``) of friction torques of up to 0.28 N m
  (``max_friction_torque``).
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, plotting, simulate
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import JointTorque, LinkForce, Pulse, TcpForce
from planar3dof.trajectory import minimum_jerk

Q_START_DEG = [-30.0, 60.0, 30.0]  # start of the move, at rest
Q_END_DEG = [60.0, -30.0, -45.0]  # end of the move
T_MOVE = (0.1, 1.0)  # s, start and duration of the minimum-jerk move
KP = [400.0, 250.0, 60.0]  # N m/rad, joint PD stiffness
KD = [40.0, 25.0, 6.0]  # N m s/rad, joint PD damping
SAMPLE_RATE = 1000.0  # Hz, controller and observer rate
K_I = 50.0  # 1/s, observer gain (time constant 1/K_I = 20 ms)
IMPACT = (0.5, 0.03, [-40.0, 25.0])  # TCP impact: start (s), duration (s), force [F_x, F_y] (N)
PUSH = (1, 0.3, 1.4, 0.8, [12.0, -8.0])  # link, distance (m), start (s), duration (s), force (N)
T_FINAL = 2.4  # s
STEP_TORQUE, STEP_AT = [3.0, -2.0, 1.0], 0.05  # N m, s: joint torque step on the resting arm


# %% The observer (Problems 2.7.3-2.7.5)
def known_momentum_rate(model, q, dq, friction=True) -> np.ndarray:
    """The part of dp/dt that the model predicts without the motor torque, in N m.

    Parameters
    ----------
    model : Arm
    q, dq : ndarray, shape (3,)
        Measured joint angles (rad) and velocities (rad/s).
    friction : bool
        Whether the modelled joint friction torque belongs to the known part.
    """
    # BEGIN SOLUTION (Problem 2.7.3) the momentum change without tau and tau_ext
    # HINT: Christoffel property dM/dt = C + C^T; model.coriolis_matrix(q, dq), model.gravity(q),
    # HINT: model.friction_torque(dq)
    beta = model.coriolis_matrix(q, dq).T @ dq - model.gravity(q)
    if friction:
        beta = beta + model.friction_torque(dq)
    # END SOLUTION
    return beta


def observer_step(p_hat, r, tau, beta, p, gain, period):
    """One sample of the discrete observer: the new momentum estimate and residual.

    Parameters
    ----------
    p_hat : ndarray, shape (3,)
        Momentum estimate of the previous sample, N m s.
    r : ndarray, shape (3,)
        Residual of the previous sample, N m.
    tau : ndarray, shape (3,)
        Commanded torque held over the interval just ended, N m.
    beta : ndarray, shape (3,)
        `known_momentum_rate` at the previous sample, N m.
    p : ndarray, shape (3,)
        Momentum of the new measurement, M(q) dq, N m s.
    gain : ndarray, shape (3,)
        K_I in 1/s.
    period : float
        Sample period T in s.

    Returns
    -------
    p_hat, r : ndarray, shape (3,)
    """
    # BEGIN SOLUTION (Problems 2.7.4-2.7.5) integrate the predicted momentum, feed back r
    # HINT: forward Euler over one period of dp_hat/dt = tau + beta + r; then r = K_I (p - p_hat)
    p_hat = p_hat + period * (tau + beta + r)
    r = gain * (p - p_hat)
    # END SOLUTION
    return p_hat, r


class MomentumObserverBlock:
    """The observer of the two blanks as a sampled block (``simulate(..., blocks={"r": ...})``).

    The block keeps no state of a run: its memory ``(T, p_hat, beta, r)`` of the last
    sample is returned by ``start`` and ``update`` and kept by the simulation
    (planar3dof.blocks); its output is the residual r (3,) in N m.

    Parameters
    ----------
    model : Arm
    gain : float or array_like, shape (3,)
        K_I in 1/s (K_I T < 1 for a response without overshoot).
    friction : bool
        Whether the modelled friction is part of the known torques.
    """

    def __init__(self, model, gain, friction=True) -> None:
        self.model, self.friction = model, friction
        self.gain = np.broadcast_to(np.asarray(gain, dtype=float), (3,)).copy()

    def start(self, t0, state, period):
        """The first measurement: p_hat = p = M(q) dq and r = 0, nothing to integrate yet."""
        if period is None or self.gain.max() * period >= 2.0:
            raise ValueError("the observer needs a sample period with K_I T < 2")
        beta = known_momentum_rate(self.model, state.q, state.dq, self.friction)
        return (period, self.model.mass_matrix(state.q) @ state.dq, beta, np.zeros(3)), np.zeros(3)

    def update(self, t, state, tau, memory):
        """One sample: the memory of the previous one and tau, held over the interval between."""
        period, p_hat, beta, r = memory
        p = self.model.mass_matrix(state.q) @ state.dq
        p_hat, r = observer_step(p_hat, r, tau, beta, p, self.gain, period)
        beta = known_momentum_rate(self.model, state.q, state.dq, self.friction)
        return (period, p_hat, beta, r), r


# %% The scenario
def run(arm, rate, t_final, impact=IMPACT, push=PUSH, gain=K_I):
    """The move under a joint PD with gravity compensation, with two observers (friction
    modelled / ignored), hit by the TCP impact and the push on a link."""
    path = minimum_jerk(np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG), *T_MOVE)
    link, distance, start, duration, force = push
    tau_ext = ControllerSum(impact=TcpForce(Pulse(*impact)),  # the torques of both add up
                            push=LinkForce(link, distance, Pulse(start, duration, force)))
    return simulate(arm, ControllerSum(pd=JointPD(KP, KD, path), g=gravity_compensation),
                    np.deg2rad(Q_START_DEG), t_final=t_final, sample_rate=rate, tau_ext=tau_ext,
                    blocks={"r": MomentumObserverBlock(arm, gain),
                            "r_nf": MomentumObserverBlock(arm, gain, friction=False)})


def step_response(arm, rate, gain=K_I, samples=60):
    """Torque step on the arm at rest (held by gravity compensation and a stiff PD)."""
    hold = ControllerSum(pd=JointPD(KP, KD, np.deg2rad(Q_START_DEG)), g=gravity_compensation)
    result = simulate(arm, hold, np.deg2rad(Q_START_DEG), t_final=STEP_AT + samples / rate,
                      sample_rate=rate, tau_ext=JointTorque(Pulse(STEP_AT, 10.0, STEP_TORQUE)),
                      blocks={"r": MomentumObserverBlock(arm, gain)})
    n = np.round((result.t - STEP_AT) * rate)
    after = n >= 0
    expected = (1.0 - (1.0 - gain / rate) ** n[after])[:, None] * np.asarray(STEP_TORQUE)
    return result, n[after], result.signals["r"][after], expected


def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm()
    # quick: the move sampled at half the rate, the push right after it
    rate, impact, push, t_final = ((SAMPLE_RATE / 2, (0.5, 0.03, IMPACT[2]),
                                    (*PUSH[:2], 1.15, 0.3, PUSH[4]), 1.45)
                                   if quick else (SAMPLE_RATE, IMPACT, PUSH, T_FINAL))
    result = run(arm, rate, t_final, impact, push)
    t, r, r_nf, ext = result.t, result.signals["r"], result.signals["r_nf"], result.tau_ext
    friction = arm.friction_torque(result.dq)
    free, hit = t < impact[0], (t >= impact[0]) & (t < impact[0] + 0.2)
    settled = (t >= push[2] + push[3] - 0.15) & (t < push[2] + push[3])
    step, n, r_step, expected = step_response(arm, SAMPLE_RATE)
    tc = int(round(SAMPLE_RATE / K_I))  # samples in the time constant 1/K_I
    figures = [_figure_residual(out, t, r, r_nf, ext, friction, impact, push, rate),
               _figure_step(out, n, r_step, expected, tc)]
    return {
        "success": bool(result.success and step.success),
        "gain_K_I": K_I, "sample_period": 1.0 / SAMPLE_RATE,  # 1/s, s
        # all in N m: before the impact, the largest |r| and |tau| (commanded, for scale)
        "max_free_residual": float(np.abs(r[free]).max()),
        "max_free_torque": float(np.abs(result.tau[free]).max()),
        # the peaks of the impact per joint, true and seen in r
        "impact_peak_true": np.abs(ext[hit]).max(axis=0).round(4).tolist(),
        "impact_peak_residual": np.abs(r[hit]).max(axis=0).round(4).tolist(),
        # the push: the largest error in its last 0.15 s, the true torque and r at its end
        "push_steady_error": float(np.abs(r[settled] - ext[settled]).max()),
        "push_torque": ext[settled][-1].round(4).tolist(),
        "push_residual": r[settled][-1].round(4).tolist(),
        # in free motion: the residual without friction model against -K_f dq, and |K_f dq|
        "friction_residual_error": float(np.abs(r_nf[free] - friction[free]).max()),
        "max_friction_torque": float(np.abs(friction[free]).max()),
        "step_max_deviation": float(np.abs(r_step - expected).max()),  # N m
        "step_fraction_after_time_constant": (r_step[n == tc][0] / STEP_TORQUE).round(5).tolist(),
        "step_expected_after_time_constant": float(1 - (1 - K_I / SAMPLE_RATE) ** tc),
        "figures": figures,
    }


# %% Figures
def _figure_residual(out, t, r, r_nf, ext, friction, impact, push, rate):
    fig, axes = plotting.task_figure(22, f"Momentum observer ($K_I$ = {K_I:g} 1/s, {rate:g}"
                                     " Hz): residual r vs the true external torque", 4,
                                     figsize=(9.6, 10.0))
    for i in range(3):
        plotting.plot_residuals(axes[i], t, r, true=ext, joints=[i],
                                quantity=f"joint {i + 1} torque")
    axes[0].set_title(f"impact at the TCP at {impact[0]:g} s ({1e3 * impact[1]:.0f} ms) during "
                      f"the move; push on link {push[0] + 1} from {push[2]:g} s", fontsize=10)
    axes[2].set_title("a force on link 2 (the push) does not reach joint 3", fontsize=10)
    plotting.plot_errors(axes[3], t, r_nf - r, labels=[f"joint {i + 1}" for i in range(3)],
                         unit="N m", quantity=r"$r_{nf} - r$", reference=friction,
                         reference_label=r"friction torque $-K_f\dot q$")
    axes[3].set_title("residual without minus with the friction model: an observer without it "
                      "adds the friction torque to r", fontsize=10)
    return plotting.save_figure(fig, out, "task22_residual.png")


def _figure_step(out, n, r_step, expected, tc):
    fig, axes = plotting.task_figure(22, "Estimator dynamics: torque step on the arm at rest",
                                     ncols=2, figsize=(12.0, 4.6), sharex=False)
    fraction = r_step / STEP_TORQUE
    cases = {f"$r_{i + 1} / \\tau_{{ext,{i + 1}}}$": fraction[:, i] for i in range(3)}
    dots = {k: {"ls": "none", "marker": "o", "ms": m} for k, m in zip(cases, (7, 5, 3))}  # overlap
    cases[r"$1 - (1 - K_I T)^n$"] = expected[:, 0] / STEP_TORQUE[0]
    plotting.plot_cases(axes[0], n, cases, unit="-", quantity="fraction of the step", styles=dots,
                        xlabel="samples n after the step", colors=[*plotting.JOINT_COLORS, "k"],
                        title=f"each joint follows a first-order lag (dotted: $1/K_I$ = {tc} "
                        "samples)")
    plotting.mark_times(axes[0], tc, color="0.4")
    plotting.plot_errors(axes[1], n, 1e3 * (r_step - expected), unit="mN m",
                         xlabel="samples n after the step", quantity="r - prediction",
                         labels=[f"joint {i}" for i in (1, 2, 3)])
    axes[1].set_title(f"deviation from the prediction, steps of up to {max(STEP_TORQUE):g} N m",
                      fontsize=10)
    return plotting.save_figure(fig, out, "task22_step_response.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
