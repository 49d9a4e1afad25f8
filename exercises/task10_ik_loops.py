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
  best gain balances the two modes (``gradient_optimal_gain``, 0.454), just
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

import matplotlib.patches as mpatches
import numpy as np

from planar3dof import Arm, ik, wrap_angle
from planar3dof.course import output_dir
from planar3dof.plotting import save_figure, task_figure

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
    # HINT: the gradient of H(q) with respect to q is -J^T e
    raise NotImplementedError(
        "Task 10 (Problem 2.3.3): the gradient step that descends H = |e|^2 / 2"
    )
    return dq


def newton_update(J, e, gain) -> np.ndarray:
    """Joint step dq (3,) in rad of Newton's method, for J (3, 3), e (3,) and the gain K."""
    # HINT: f(q + dq) ~ f(q) + J dq = x_d; solve J dq = e (np.linalg.solve), do not invert J
    raise NotImplementedError(
        "Task 10 (Problem 2.3.1): the Newton step that solves the linearised equation"
    )
    return dq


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
    errors = []
    for k in range(max_iter + 1):
        e = ik.pose_error(arm, x_d, q)  # x_d - f(q), orientation wrapped
        errors.append(e)
        if np.linalg.norm(e) <= tol:
            return LoopRun(gain, q, np.array(errors), True)
        if k == max_iter:
            break
        try:
            q = wrap_angle(q + update(arm.jacobian(q), e, gain))
        except np.linalg.LinAlgError:  # Newton at an exactly singular Jacobian
            break
    return LoopRun(gain, q, np.array(errors), False)


def gain_grid(first, last, step) -> np.ndarray:
    return np.round(np.arange(first, last + step / 2, step), 9)


def measured_limit(runs) -> float:
    """Largest gain of a sweep whose loop converged."""
    return max(r.gain for r in runs if r.converged)


# %% Block diagrams
def _box(ax, x, y, text, width=1.0, height=0.6):
    ax.add_patch(mpatches.FancyBboxPatch((x - width / 2, y - height / 2), width, height,
                                         boxstyle="round,pad=0.02", fc="#F2F2F2", ec="black",
                                         lw=1.3))
    ax.text(x, y, text, ha="center", va="center", fontsize=12)


def _junction(ax, x, y, signs, r=0.22):
    """A summing junction; signs maps "left"/"bottom" to the sign of that input."""
    ax.add_patch(mpatches.Circle((x, y), r, fc="white", ec="black", lw=1.3))
    ax.text(x, y, r"$\Sigma$", ha="center", va="center", fontsize=10)
    spots = {"left": (x - 1.6 * r, y + 0.9 * r), "bottom": (x + 0.9 * r, y - 1.6 * r)}
    for side, sign in signs.items():
        ax.text(*spots[side], sign, ha="center", va="center", fontsize=13, fontweight="bold")


def _wire(ax, points, label=None, where=0, offset=(0.0, 0.17), arrow=True, dashed=False):
    points = np.asarray(points, dtype=float)
    ls = "--" if dashed else "-"
    ax.plot(points[:-1, 0], points[:-1, 1], color="black", lw=1.2, ls=ls)
    ax.annotate("", xy=points[-1], xytext=points[-2],
                arrowprops=dict(arrowstyle="-|>" if arrow else "-", lw=1.2, color="black",
                                ls=ls, shrinkA=0, shrinkB=0))
    if label is not None:
        mid = (points[where] + points[where + 1]) / 2 + offset
        ax.text(*mid, label, ha="center", va="bottom", fontsize=11)


def _dot(ax, x, y):
    ax.plot(x, y, "o", color="black", ms=4.5)


def draw_loop(ax, step_block: str, name: str, law: str, stable: str) -> None:
    """The loop of Problem 2.3.6 with the joint step block ``step_block``."""
    r = 0.22
    y0, y_back, y_fk, x_fk = 0.0, -0.95, -1.75, 4.75
    x_s1, x_k, x_j, x_s2, x_d, x_out = 1.3, 2.5, 3.9, 5.7, 6.95, 8.3
    _junction(ax, x_s1, y0, {"left": "+", "bottom": "\N{MINUS SIGN}"})
    _junction(ax, x_s2, y0, {"left": "+", "bottom": "+"})
    _box(ax, x_k, y0, r"$K$", width=0.8)
    _box(ax, x_j, y0, step_block, width=1.3)
    _box(ax, x_d, y0, r"$z^{-1}$", width=0.9)
    _box(ax, x_fk, y_fk, r"$f(q)$", width=1.3)
    _wire(ax, [(0.0, y0), (x_s1 - r, y0)], r"$x_d$")
    _wire(ax, [(x_s1 + r, y0), (x_k - 0.4, y0)], r"$e_k$")
    _wire(ax, [(x_k + 0.4, y0), (x_j - 0.65, y0)])
    _wire(ax, [(x_j + 0.65, y0), (x_s2 - r, y0)], r"$\Delta q_k$")
    _wire(ax, [(x_s2 + r, y0), (x_d - 0.45, y0)], r"$q_{k+1}$")
    _wire(ax, [(x_d + 0.45, y0), (x_out + 0.9, y0)], r"$q_k$", offset=(-0.35, 0.17))
    # the delay feeds q_k back to the sum and to the Jacobian; q_0 is its initial state
    _dot(ax, x_out - 0.6, y0)
    _wire(ax, [(x_out - 0.6, y0), (x_out - 0.6, y_back), (x_s2, y_back), (x_s2, y0 - r)])
    _dot(ax, x_s2, y_back)
    _wire(ax, [(x_s2, y_back), (x_j, y_back), (x_j, y0 - 0.3)], dashed=True)
    ax.text(x_j + 0.1, (y_back + y0 - 0.3) / 2, r"$J$ at $q_k$", fontsize=9, va="center",
            ha="left", style="italic")
    _wire(ax, [(x_d, 0.85), (x_d, 0.3)])
    ax.text(x_d, 0.9, r"$q_0$ (initial guess)", ha="center", va="bottom", fontsize=10)
    # the forward kinematics closes the loop
    _dot(ax, x_out, y0)
    _wire(ax, [(x_out, y0), (x_out, y_fk), (x_fk + 0.65, y_fk)])
    _wire(ax, [(x_fk - 0.65, y_fk), (x_s1, y_fk), (x_s1, y0 - r)], r"$f(q_k)$", where=0)
    ax.text(x_out + 0.95, y0, r"  $q$", ha="left", va="center", fontsize=12)
    ax.set_title(f"{name}: {law}   (stable for {stable})", fontsize=11)
    ax.set_xlim(-0.2, 9.6)
    ax.set_ylim(-2.25, 1.35)
    ax.set_aspect("equal")
    ax.axis("off")


# %% Run and plot


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    x_d = np.array([*X_D, np.deg2rad(PHI_D_DEG)])
    q0 = np.deg2rad(Q0_DEG)

    # gain sweeps
    g_first, g_last, g_step = (0.20, 0.50, 0.05) if quick else GRADIENT_GAINS
    n_first, n_last, n_step = (0.25, 2.25, 0.25) if quick else NEWTON_GAINS
    gradient_runs = [run_loop(arm, x_d, q0, transpose_update, K, max_iter=GRADIENT_MAX_ITER)
                     for K in gain_grid(g_first, g_last, g_step)]
    newton_runs = [run_loop(arm, x_d, q0, newton_update, K, max_iter=NEWTON_MAX_ITER)
                   for K in gain_grid(n_first, n_last, n_step)]
    best_g = max((r for r in gradient_runs if r.converged), key=lambda r: r.gain)
    q_star = best_g.q  # the solution the gradient loop reaches near its limit
    g_bound = ik.gradient_gain_limit(arm, q_star)
    g_bound_start = ik.gradient_gain_limit(arm, q0)
    g_optimal = ik.gradient_optimal_gain(arm, q_star)
    g_safe = ik.gradient_safe_gain(arm)
    n_bound = ik.newton_gain_limit()

    # figure 1: the two loops
    fig, axes = task_figure(10, "The iterative inverse kinematics as a feedback loop",
                            nrows=2, figsize=(9.0, 7.6), sharex=False)
    draw_loop(axes[0], r"$J^T(q_k)$", "gradient method",
              r"$q_{k+1} = q_k + K\,J^T(q_k)\,(x_d - f(q_k))$",
              r"$0 < K < 2/\sigma_{max}^2(J)$")
    draw_loop(axes[1], r"$J^{-1}(q_k)$", "Newton's method",
              r"$q_{k+1} = q_k + K\,J^{-1}(q_k)\,(x_d - f(q_k))$", r"$0 < K < 2$")
    fig.text(0.5, 0.01, r"$z^{-1}$: unit delay (one iteration). A Simulink integrator "
             r"with a fixed Euler step $h$ is the same loop with the gain $K h$.",
             ha="center", fontsize=10)
    figures = [save_figure(fig, out, "task10_loop_schemes.png")]

    # figure 2: iterations against gain
    fig, axes = task_figure(10, f"Gain sweep from $q_0$ = {Q0_DEG} deg: iterations "
                            f"to reach |e| $\\leq$ {TOL:g}", nrows=2, figsize=(8.6, 7.0),
                            sharex=False)
    panels = (
        (axes[0], gradient_runs, GRADIENT_MAX_ITER, "gradient method ($J^T$)",
         [(g_bound, "-", "analytic bound at the solution"),
          (g_bound_start, ":", "bound evaluated at $q_0$"),
          (g_optimal, "-.", "optimal gain at the solution"),
          (g_safe, (0, (5, 2, 1, 2, 1, 2)), "ik.gradient_safe_gain")]),
        (axes[1], newton_runs, NEWTON_MAX_ITER, "Newton's method ($J^{-1}$)",
         [(n_bound, "-", "analytic bound"), (1.0, "-.", "K = 1: quadratic")]),
    )
    for ax, runs, max_iter, name, marks in panels:
        ok = [r for r in runs if r.converged]
        bad = [r for r in runs if not r.converged]
        ax.plot([r.gain for r in ok], [r.iterations for r in ok], "o-", color="#0072B2",
                ms=4, label="converged")
        ax.plot([r.gain for r in bad], [max_iter] * len(bad), "x", color="#D55E00", ms=7,
                mew=1.8, label=f"not converged in {max_iter} iterations")
        for value, style, label in marks:
            ax.axvline(value, color="black", ls=style, lw=1.2,
                       label=f"{label} ({value:.3g})")
        limit = measured_limit(runs)
        ax.set_title(f"{name}: largest converging gain of the sweep {limit:.3g}", fontsize=10)
        ax.set_yscale("log")
        ax.set_xlabel("gain K [-]")
        ax.set_ylabel("iterations [-]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5)
    figures.append(save_figure(fig, out, "task10_gain_sweep.png"))

    fewest_g = min((r for r in gradient_runs if r.converged), key=lambda r: r.iterations)
    fewest_n = min((r for r in newton_runs if r.converged), key=lambda r: r.iterations)
    return {
        "gradient_measured_limit": float(measured_limit(gradient_runs)),
        "gradient_analytic_bound": float(g_bound),
        "gradient_sweep_step": float(g_step),
        "gradient_bound_at_start": float(g_bound_start),
        "gradient_optimal_gain": float(g_optimal),
        "gradient_safe_gain": float(g_safe),
        "gradient_fewest_iterations": fewest_g.iterations,
        "gradient_gain_of_fewest": float(fewest_g.gain),
        "gradient_solution_deg": np.rad2deg(q_star).tolist(),
        "newton_measured_limit": float(measured_limit(newton_runs)),
        "newton_analytic_bound": float(n_bound),
        "newton_sweep_step": float(n_step),
        "newton_fewest_iterations": fewest_n.iterations,
        "newton_gain_of_fewest": float(fewest_n.gain),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
