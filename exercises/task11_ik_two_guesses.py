"""Task 11 - Inverse kinematics from two initial guesses (lab 3.3).

The loops of Task 10 solve f(q) = x_d for x_d = [0.93 m, 0.19 m, 35 deg],
once from q0 = [0, -15, 35] deg and once from q0 = [10, 0, 45] deg, each with
Newton's method (gain 1) and the gradient method (a gain below its stability
bound, see Task 10). The first figure shows |e_k| = |x_d - f(q_k)| at every
iteration on a log scale; the second shows the arm at the guesses and at the
solutions found. Each result is checked against the two closed-form
solutions of the pose (elbow up, q2 < 0, and elbow down, q2 > 0).

What to take away:

* From the first guess both methods reach a true solution, f(q) = x_d to
  1e-10 (``cases.final_error``). Newton takes 7 iterations
  (``cases.iterations``), and near the end the exponent of the error doubles
  at each step (quadratic convergence). The gradient method falls by a
  constant factor per step (a straight line on the log scale) and needs
  hundreds of iterations (870 from guess 1, 903 from guess 2).
* They need not find the same solution. The first Newton step is large and
  lands on the other branch: Newton ends elbow down, the gradient method,
  which creeps downhill, ends elbow up, on the side of the guess
  (``cases.solution``; the two closed-form solutions are ``solutions_deg``).
  Which solution an iterative method returns depends on the guess and the
  method.
* The second guess has q2 = 0: links 1 and 2 are aligned, det J = l1 l2 sin q2
  = 0. Why can Newton's method take no step from there (think of the step
  you wrote in Task 10), and what does the solver return instead
  (``cases.status``)?
* Why does the gradient method still get away from this guess, and which
  part of the error can its step not act on while q2 = 0? The script also
  reports a damped least squares step (ik.damped_least_squares) from this
  guess for comparison (``damped_least_squares_from_guess_2``).
"""

# Student version, generated from solutions/task11_ik_two_guesses.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ik, wrap_angle
from planar3dof.course import output_dir
from planar3dof.plotting import (
    plot_configurations,
    plot_error_histories,
    plot_targets,
    save_figure,
    task_figure,
)

X_D = [0.93, 0.19]  # desired TCP position in m
PHI_D_DEG = 35.0  # desired TCP orientation
GUESSES_DEG = {"guess 1": [0.0, -15.0, 35.0], "guess 2 (q2 = 0)": [10.0, 0.0, 45.0]}  # deg
NEWTON_GAIN = 1.0  # stable for 0 < K < 2, quadratic at 1
GRADIENT_GAIN = 0.3  # below the bound 2 / sigma_max^2 at both solutions (0.41, 0.46; Task 10)
TOL = 1e-10  # stop when |e| <= TOL
MAX_ITER = 5000  # for the gradient method; Newton stops after 100
ZOOM = 15  # iterations shown in the left panel
METHOD_COLORS = {"newton": "#0072B2", "gradient": "#D55E00"}
METHOD_NAMES = {"newton": "Newton", "gradient": "gradient"}


# %% Solve and check
def solve(arm, x_d, q0) -> dict:
    """Both methods of Task 10 from the initial guess q0 (rad): {"newton": ..., "gradient": ...}."""
    # HINT: ik.newton(arm, x_d, q0, gain=...) and ik.gradient(...) return an IKResult each
    raise NotImplementedError("Task 11: run both iterative methods from the guess q0")
    return {"newton": newton, "gradient": gradient}


def which_solution(arm, x_d, q) -> str | None:
    """Name of the closed-form solution equal to q ("elbow up"/"elbow down"), else None."""
    # HINT: ik.solutions(arm, x_d) lists [elbow up, elbow down]; compare angles modulo 2 pi
    raise NotImplementedError("Task 11: compare q with the closed-form solutions of x_d")


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    x_d = np.array([*X_D, np.deg2rad(PHI_D_DEG)])
    guesses = {name: np.deg2rad(q) for name, q in GUESSES_DEG.items()}
    runs = {(guess, method): result for guess, q0 in guesses.items()
            for method, result in solve(arm, x_d, q0).items()}
    first, second = guesses

    fig, axes = task_figure(11, "Error per iteration for x_d = [0.93 m, 0.19 m, 35 deg]",
                            ncols=2, figsize=(12.0, 5.4), sharex=False)
    labels = {(guess, method): f"{METHOD_NAMES[method]}, {guess}" for guess, method in runs}
    styles = {label: {"ls": "-" if guess == first else "--", "marker": "o" if method == "newton"
                      else None, "ms": 4} for (guess, method), label in labels.items()}
    for ax in axes:
        plot_error_histories(ax, {labels[key]: r for key, r in runs.items()}, styles=styles,
                             colors=[METHOD_COLORS[method] for _, method in runs], tol=TOL,
                             quantity=r"$|e_k| = |x_d - f(q_k)|$", legend=None)
    axes[0].set(xlim=(-0.5, ZOOM + 0.5), ylim=(3e-14, 3e3))
    axes[0].set_title(f"first {ZOOM} iterations: at q2 = 0 only the gradient step exists",
                      fontsize=10)
    axes[1].set_title("all iterations: Newton needs a few, the gradient method hundreds",
                      fontsize=10)
    axes[1].sharey(axes[0])
    fig.legend(*axes[1].get_legend_handles_labels(), loc="outside lower center", ncols=3,
               fontsize=9)
    figures = [save_figure(fig, out, "task11_error_per_iteration.png")]

    fig, axes = task_figure(11, "Initial guesses (faint) and the solutions found",
                            ncols=2, figsize=(11.0, 5.0), sharex=False)
    for ax, (guess, q0) in zip(axes, guesses.items()):
        found = {m: runs[guess, m].q for m in METHOD_NAMES if runs[guess, m].success}
        names = [f"{METHOD_NAMES[m]}: {which_solution(arm, x_d, q)}, "
                 f"{np.rad2deg(q).round(1).tolist()} deg" for m, q in found.items()]
        plot_configurations(ax, arm, [q0, *found.values()], alphas=[0.3] + [0.9] * len(found),
                            labels=[f"{guess}: {GUESSES_DEG[guess]} deg", *names],
                            colors=[None, *(METHOD_COLORS[m] for m in found)], legend=None,
                            title=guess if len(found) == 2 else f"{guess}: no Newton step exists")
        plot_targets(ax, x_d, numbered=False, label="target $x_d$", size=12)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8.5)
    figures.append(save_figure(fig, out, "task11_configurations.png"))

    cases = {f"{method}, {guess}": {  # one column per method and guess in the printed table
        "success": bool(result.success),
        "status": result.status.label,  # how the run ended; result.reason says more
        "iterations": result.iterations,
        "final_error": float(np.linalg.norm(ik.pose_error(arm, x_d, result.q))),
        "q_deg": np.rad2deg(result.q).tolist(),
        "solution": which_solution(arm, x_d, result.q) if result.success else None,
        "finite": bool(np.isfinite(result.q).all() and np.isfinite(result.errors).all()),
    } for (guess, method), result in runs.items()}
    dls = ik.damped_least_squares(arm, x_d, guesses[second], tol=TOL)
    up, down = ik.solutions(arm, x_d)
    return {
        "cases": cases,
        "solutions_deg": {"elbow up": np.rad2deg(up).tolist(),
                          "elbow down": np.rad2deg(down).tolist()},
        "damped_least_squares_from_guess_2": {"success": bool(dls.success),
                                              "iterations": dls.iterations,
                                              "solution": which_solution(arm, x_d, dls.q)},
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
