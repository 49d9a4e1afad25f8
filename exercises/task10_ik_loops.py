"""Task 10 - Iterative inverse kinematics loops (lab 3.3).

Both iterative inverse kinematics methods of lab section 2.3 are one feedback
loop (Problem 2.3.6): the pose error e = x_d - f(q_k) is amplified by a gain K,
mapped to a joint step dq_k, and added to q_k by a unit delay,
q_{k+1} = q_k + dq_k. The forward kinematics closes the loop. You write the
two update laws, the joint step of each method (which matrix, evaluated at
q_k, turns the amplified error into dq_k?); the script runs the loop with them,
draws both loops as block diagrams and sweeps the gain.

What to take away from the figures and the printed numbers:

* The loop is an integrator in disguise. With a Simulink integrator and a
  fixed-step Euler solver of step h, the integrator is this unit delay with
  the gain K h. In continuous time the loop would settle for any K > 0; the
  upper limit of the gain comes from taking finite steps.
* Newton's loop is stable for 0 < K < 2 on any arm
  (``newton_analytic_bound``), and with K = 1 it converges quadratically, in a
  handful of iterations (7 here, ``newton_fewest_iterations``, at
  ``newton_gain_of_fewest`` = 1). The gradient loop is stable for
  K < 2 / sigma_max^2(J) at the solution (0.463 here,
  ``gradient_analytic_bound``), which depends on the arm and the
  configuration.
* The gain sweep shows the trade-off. For the gradient method each error
  mode i shrinks by |1 - K sigma_i^2| per step. Raising K speeds up the slow
  mode (smallest sigma), but the fast mode starts to overshoot (flip sign at
  every step) above 1/sigma_max^2. Close to the bound 2/sigma_max^2 it hardly
  decays any more, and above the bound it grows: the loop never settles. The
  best gain balances the two modes (``gradient_optimal_gain``, 0.453), just
  below the bound here; the sweep needs the fewest iterations at K = 0.45
  (``gradient_gain_of_fewest``). For Newton all modes shrink by |1 - K|,
  fastest at K = 1. The measured limits (``gradient_measured_limit`` 0.46,
  ``newton_measured_limit`` 1.95) agree with the analytic bounds to the
  resolution of the sweep (``gradient_sweep_step``, ``newton_sweep_step``).
* The gradient loop's bound at the start (another configuration) is lower
  than the one at the solution (0.333, ``gradient_bound_at_start``), so it is
  only an estimate. The safe default gain of planar3dof.ik stays below the
  bound at every configuration, but it is slow (0.154,
  ``gradient_safe_gain``).
* The gradient method needs hundreds of iterations even at its best gain (555,
  ``gradient_fewest_iterations``): its slowest mode shrinks by
  1 - K sigma_min^2 per step, and sigma_min of J is small here. Newton needs a
  3x3 linear solve per step instead of a matrix-vector product, but only a few
  steps.
"""

# Student version, generated from solutions/task10_ik_loops.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
from dataclasses import dataclass

import numpy as np

from planar3dof import Arm, ik, wrap_angle
from planar3dof.course import output_dir
from planar3dof.plotting import draw_ik_loop, plot_sweep, save_figure, task_figure

X_D = [0.93, 0.19]  # desired TCP position in m (the Task 11 target)
PHI_D_DEG = 35.0  # desired TCP orientation
Q0_DEG = [0.0, -15.0, 35.0]  # initial guess (the regular one of Task 11)
TOL = 1e-10  # stop when |e| <= TOL (m and rad weighted alike)
GRADIENT_GAINS = (0.10, 0.55, 0.01)  # sweep: first, last, step
NEWTON_GAINS = (0.10, 2.50, 0.05)
GRADIENT_MAX_ITER = 3000
NEWTON_MAX_ITER = 1000


# %% The update laws (Problems 2.3.1 and 2.3.3)
def transpose_update(J, e, gain) -> np.ndarray:
    """Joint step dq (3,) in rad of the gradient method, for J (3, 3), e (3,) and the gain K."""
    # HINT: e = x_d - f(q) and de/dq = -J(q); differentiate H by the chain rule, then step
    # HINT: against the gradient, scaled by the gain
    raise NotImplementedError(
        "Task 10 (Problem 2.3.3): the gradient step that descends H = |e|^2 / 2"
    )
    return dq


def newton_update(J, e, gain) -> np.ndarray:
    """Joint step dq (3,) in rad of Newton's method, for J (3, 3), e (3,) and the gain K."""
    # HINT: ask for f(q + dq) = x_d with f linearised at q_k; use np.linalg.solve, do not invert J
    raise NotImplementedError(
        "Task 10 (Problem 2.3.1): the Newton step that solves the linearised equation"
    )
    return dq


# The matrix of each update law, as the figures label it. It is the answer to the two blanks
# above: the reference solution lists it in the string below, the student version leaves the
# string empty and its figures show a question mark.
LAW_MATRICES = {"gradient": "?", "newton": "?"}
LAW_MATRICES.update(line.split(" = ") for line in r"""
""".splitlines() if " = " in line)


# %% The loop of Problem 2.3.6
@dataclass(frozen=True)
class LoopRun:
    """One run of the loop: the last iterate, the error history and whether it converged."""

    gain: float
    q: np.ndarray  # rad, wrapped
    errors: np.ndarray  # (iterations + 1, 3): e_k in m, m, rad
    converged: bool

    @property
    def iterations(self) -> int:
        return len(self.errors) - 1


def run_loop(arm, x_d, q0, update, gain, tol=TOL, max_iter=1000) -> LoopRun:
    """Iterate q_{k+1} = q_k + update(J(q_k), e_k, gain) until |e_k| <= tol or max_iter steps."""
    q = wrap_angle(np.asarray(q0, dtype=float))
    errors = [ik.pose_error(arm, x_d, q)]  # e_k = x_d - f(q_k), orientation wrapped
    try:
        while np.linalg.norm(errors[-1]) > tol and len(errors) <= max_iter:
            q = wrap_angle(q + update(arm.jacobian(q), errors[-1], gain))
            errors.append(ik.pose_error(arm, x_d, q))
    except np.linalg.LinAlgError:  # Newton at an exactly singular Jacobian: no step
        pass
    return LoopRun(gain, q, np.array(errors), bool(np.linalg.norm(errors[-1]) <= tol))


# %% Run and plot


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    x_d = np.array([*X_D, np.deg2rad(PHI_D_DEG)])
    q0 = np.deg2rad(Q0_DEG)
    gains = {"gradient": (0.20, 0.50, 0.05) if quick else GRADIENT_GAINS,
             "newton": (0.25, 2.25, 0.25) if quick else NEWTON_GAINS}
    caps = {"gradient": GRADIENT_MAX_ITER, "newton": NEWTON_MAX_ITER}
    grid = {name: np.round(np.arange(first, last + step / 2, step), 9)  # last gain included
            for name, (first, last, step) in gains.items()}
    runs = {name: [run_loop(arm, x_d, q0, update, K, max_iter=caps[name]) for K in grid[name]]
            for name, update in (("gradient", transpose_update), ("newton", newton_update))}
    # the runs that converged, in the order of the (ascending) gains
    converged = {name: [r for r in rs if r.converged] for name, rs in runs.items()}
    fewest = {name: min(ok, key=lambda r: r.iterations) for name, ok in converged.items()}
    # the solution the gradient loop reaches at its largest converging gain, the gains there
    q_star = converged["gradient"][-1].q
    marks = {"gradient": {"analytic bound at the solution": ik.gradient_gain_limit(arm, q_star),
                          "bound evaluated at $q_0$": ik.gradient_gain_limit(arm, q0),
                          "optimal gain at the solution": ik.gradient_optimal_gain(arm, q_star),
                          "ik.gradient_safe_gain": ik.gradient_safe_gain(arm)},
             "newton": {"analytic bound": ik.newton_gain_limit(), "K = 1: quadratic": 1.0}}

    # figure 1: the two loops
    fig, axes = task_figure(10, "The iterative inverse kinematics as a feedback loop",
                            nrows=2, figsize=(9.0, 7.6), sharex=False)
    law = r"$q_{k+1} = q_k + K\,%s\,(x_d - f(q_k))$   (stable for $0 < K < %s$)"
    draw_ik_loop(axes[0], f"${LAW_MATRICES['gradient']}$", title="gradient method: " + law % (
        LAW_MATRICES["gradient"], r"2/\sigma_{max}^2(J)"))
    draw_ik_loop(axes[1], f"${LAW_MATRICES['newton']}$", title="Newton's method: " + law % (
        LAW_MATRICES["newton"], "2"))
    fig.text(0.5, 0.01, r"$z^{-1}$: unit delay (one iteration). A Simulink integrator with a fixed "
             r"Euler step $h$ is the same loop with the gain $K h$.", ha="center", fontsize=10)
    figures = [save_figure(fig, out, "task10_loop_schemes.png")]

    # figure 2: iterations against gain
    fig, axes = task_figure(10, f"Gain sweep from $q_0$ = {Q0_DEG} deg: iterations "
                            f"to reach |e| $\\leq$ {TOL:g}", nrows=2, figsize=(8.6, 7.0),
                            sharex=False)
    for ax, (name, rs) in zip(axes, runs.items()):
        plot_sweep(ax, [r.gain for r in rs], [r.iterations for r in rs], [r.converged for r in rs],
                   cap=caps[name], marks=marks[name], xlabel="gain K [-]", ylabel="iterations [-]",
                   failed_label=f"not converged in {caps[name]} iterations")
        method = ("gradient method" if name == "gradient" else "Newton's method") + (
            f" (${LAW_MATRICES[name]}$)")
        ax.set_title(f"{method}: largest converging gain of the sweep "
                     f"{converged[name][-1].gain:.3g}", fontsize=10)
    figures.append(save_figure(fig, out, "task10_gain_sweep.png"))

    # per method: the largest converging gain of the sweep, its step and the fastest run
    numbers = {f"{name}_{key}": value for name, ok in converged.items() for key, value in {
        "measured_limit": float(ok[-1].gain), "sweep_step": float(gains[name][2]),
        "fewest_iterations": fewest[name].iterations, "gain_of_fewest": float(fewest[name].gain),
    }.items()}
    return {
        **numbers,
        "gradient_analytic_bound": float(marks["gradient"]["analytic bound at the solution"]),
        "gradient_bound_at_start": float(marks["gradient"]["bound evaluated at $q_0$"]),
        "gradient_optimal_gain": float(marks["gradient"]["optimal gain at the solution"]),
        "gradient_safe_gain": float(marks["gradient"]["ik.gradient_safe_gain"]),
        "gradient_solution_deg": np.rad2deg(q_star).tolist(),
        "newton_analytic_bound": float(marks["newton"]["analytic bound"]),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
