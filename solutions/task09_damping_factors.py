"""Task 9 - Response for three damping factors (lab 3.2).

The damped PD controller of Task 8 (damping matrix from the square-root
method, redesigned from M(q) at every call, gravity compensated) runs for
three damping factors zeta (``zetas``), in two experiments:

1. The step of Tasks 5-8, from q_i = [-60, -30, 20] deg to q_d. First figure:
   one panel per joint, one curve per zeta.
2. A small step (1 deg at most) along the slowest mode shape of the loop at
   q_d, i.e. a deflection q - q_d = a v with K_p v = omega^2 M(q_d) v
   (omega about 4.9 rad/s, ``mode_frequency``). The loop then moves in this
   one mode only and behaves like the textbook oscillator
   x'' + 2 zeta omega x' + omega^2 x = 0. Second figure.

The two blanks are that textbook oscillator: the overshoot of its step
response as a function of zeta, and its free response from rest (it has
three forms: under-, critically and over-damped).
BEGIN SOLUTION
The first maximum comes half a damped period after the start, so the
overshoot is exp(-pi zeta / sqrt(1 - zeta^2)), and zero for zeta >= 1.
END SOLUTION

What the figures and numbers show:

* Small zeta: a fast rise, but a large overshoot and a long ringing. zeta = 1:
  no overshoot of the mode and a quick settling without oscillation. In
  between, zeta = 0.7 gives a small overshoot and a settling time close to
  that of zeta = 1 (``overshoot``: about 54 %, 5.5 % and 0; ``settling_time``:
  about 4.0, 1.2 and 1.1 s).
* Along a single mode the simulation follows the textbook curve (dashed in
  the second figure, ``predicted_overshoot``, ``predicted_settling_time``),
  and every joint overshoots by the same fraction. What is left of the
  difference comes from the factorization: its modal damping is a few
  percent below zeta (Task 8; ``loop_zeta``: 0.19 and 0.68 for 0.2 and 0.7).
  The textbook formula evaluated with the damping the loop really has in
  this mode (from its eigenvalues) gives the simulated overshoot almost
  exactly (``predicted_overshoot_loop_zeta``); METHOD =
  "double_diagonalization" removes the difference altogether.
* For zeta = 1 the factorization makes every mode exactly critical, with a
  double real root, but not at the undamped frequencies: its response is
  therefore a little faster than the textbook curve drawn with the undamped
  omega (settling after about 1.1 s instead of 1.2 s).
BEGIN SOLUTION
  With zeta = 1, M s^2 + Kd s + Kp equals (M1 s + K1)^2, so the double roots
  lie at the eigenvalues of -M1^-1 K1.
END SOLUTION
* For the large step the joints do not follow the textbook numbers: the step
  excites all three modes at once, and each joint sees a mix of them with
  different frequencies (the light wrist overshoots its goal even for
  zeta = 1, by about 0.9 of its step, ``large_step_overshoot``). The ordering
  stays: more damping, less overshoot.
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, simulate_cases
from planar3dof.analysis import modes, normal_modes, overshoot, settling_time, state_matrix
from planar3dof.control import ControllerSum, DampedJointPD, damping_matrix, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.plotting import format_numbers, plot_columns, plot_errors, save_figure, task_figure

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d (as in Task 5)
KP_DIAG = (180.0, 45.0, 5.0)  # N m/rad, Task 5's stiffness, rounded
ZETAS = (0.2, 0.7, 1.0)  # the three damping factors
METHOD = "factorization"  # Task 8's design; or "double_diagonalization"
SMALL_STEP_DEG = 1.0  # largest joint deflection of the single-mode step
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad: only the designed damping acts
T_FINAL = 5.0  # s
ZETA_COLORS = ("#D55E00", "#0072B2", "#009E73")


# %% The textbook oscillator
def textbook_overshoot(zeta: float) -> float:
    """Overshoot (fraction of the step) of x'' + 2 zeta omega x' + omega^2 x = omega^2 from rest."""
    # BEGIN SOLUTION (Task 9) the overshoot of the standard second-order step response
    # HINT: the first maximum comes half a damped period after the start, at pi / omega_d
    if zeta >= 1.0:
        return 0.0
    os = float(np.exp(-np.pi * zeta / np.sqrt(1.0 - zeta**2)))
    # END SOLUTION
    return os


def textbook_release(t, omega: float, zeta: float) -> np.ndarray:
    """x(t) / x(0) for x'' + 2 zeta omega x' + omega^2 x = 0 released at rest at t = 0."""
    t = np.asarray(t, dtype=float)
    # BEGIN SOLUTION (Task 9) the free response from rest: under-, critically and over-damped
    # HINT: characteristic roots s = -zeta omega +- omega sqrt(zeta^2 - 1); x(0) = 1, x'(0) = 0
    if zeta < 1.0:
        wd = omega * np.sqrt(1.0 - zeta**2)
        x = np.exp(-zeta * omega * t) * (np.cos(wd * t)
                                         + zeta / np.sqrt(1.0 - zeta**2) * np.sin(wd * t))
    elif zeta == 1.0:
        x = (1.0 + omega * t) * np.exp(-omega * t)
    else:
        s1 = -omega * (zeta - np.sqrt(zeta**2 - 1.0))
        s2 = -omega * (zeta + np.sqrt(zeta**2 - 1.0))
        x = (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)
    # END SOLUTION
    return x


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    q_i, q_d, Kp = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG), np.diag(KP_DIAG)
    M_d = arm.mass_matrix(q_d)
    # the slowest mode of the undamped loop, Kp v = omega^2 M(q_d) v, with v^T M(q_d) v = 1
    omegas, shapes = normal_modes(M_d, Kp)
    omega, v = float(omegas[0]), shapes[:, 0]
    a = np.deg2rad(SMALL_STEP_DEG) / np.abs(v).max()  # modal amplitude of the small step
    t_final, rtol = (1.4, 1e-6) if quick else (T_FINAL, 1e-8)
    t = np.linspace(0.0, t_final, int((50 if quick else 200) * t_final) + 1)

    controllers = {zeta: ControllerSum(pd=DampedJointPD(Kp, zeta, q_d, method=METHOD),
                                       gravity=gravity_compensation) for zeta in ZETAS}

    def run(q0):  # every zeta from q0, with tolerances relative to the size of the step
        return list(simulate_cases(arm, controllers, q0, t_final=t_final, t_eval=t, rtol=rtol,
                                   atol=rtol * 0.1 * float(np.abs(q0 - q_d).max())).values())

    large, small = run(q_i), run(q_d + a * v)  # the step of Tasks 5-8; one along the mode
    # modal coordinate z = v^T M (q - q_d) (the amount of the mode in the deflection), over a
    z = [(r.q - q_d) @ (M_d @ v) / a for r in small]
    textbook = [textbook_release(t, omega, zeta) for zeta in ZETAS]
    # the damping the linear loop M x'' + Kd x' + Kp x = 0 really has in its slowest mode
    # (below zeta for the factorization), from the eigenvalues of its first-order form
    loop_zeta = [float(modes(state_matrix(M_d, damping_matrix(M_d, Kp, zeta, method=METHOD),
                                          Kp)).damping[0]) for zeta in ZETAS]  # slowest first
    large_os = np.array([overshoot(r.t, r.q, q_d) for r in large])  # per zeta, per joint
    large_ts = np.array([settling_time(r.t, r.q, q_d) for r in large])
    numbers = {
        "zetas": list(ZETAS),
        "mode_frequency": omega,  # rad/s, slowest mode at q_d
        "overshoot": [float(overshoot(t, zi, 0.0)) for zi in z],  # fraction, small step
        "predicted_overshoot": [textbook_overshoot(zeta) for zeta in ZETAS],  # textbook, zeta
        "loop_zeta": loop_zeta,  # damping factor of the slowest mode of the linear loop
        "predicted_overshoot_loop_zeta": [textbook_overshoot(zl) for zl in loop_zeta],
        "settling_time": [float(settling_time(t, zi, 0.0)) for zi in z],  # s, 2 % band, small
        "predicted_settling_time": [float(settling_time(t, x, 0.0)) for x in textbook],  # s
        "textbook_deviation": [float(np.abs(zi - x).max()) for zi, x in zip(z, textbook)],
        "large_step_overshoot": large_os.tolist(),  # fraction of the step, per zeta, per joint
        "large_step_settling_time": large_ts.tolist(),  # s, per zeta, per joint
    }

    # figure 1: the step of Tasks 5-8, one panel per joint, the goal dashed
    fig, axes = task_figure(9, "Joint responses for three damping factors", nrows=3,
                            figsize=(8.5, 8.4))
    labels = [rf"$\zeta$ = {zeta:g}" for zeta in ZETAS]
    titles = [f"joint {j + 1}: overshoot {format_numbers(os, '.0f', scale=100, unit='%')}; "
              f"settling {format_numbers(ts, '.2f', unit='s', inf=f'> {t_final:g} s')}"
              for j, (os, ts) in enumerate(zip(large_os.T, large_ts.T))]
    plot_columns(axes, t, {label: np.rad2deg(r.q) for label, r in zip(labels, large)},
                 target=np.rad2deg(q_d), quantities=["$q_1$", "$q_2$", "$q_3$"], unit="deg",
                 colors=ZETA_COLORS, titles=titles)
    figures = [save_figure(fig, out, "task09_damping_factors.png")]

    # figure 2: a small step along the slowest mode against the textbook oscillator
    fig, axes = task_figure(9, f"A small step along the slowest mode ($\\omega$ = {omega:.2f} "
                            "rad/s)", nrows=2, figsize=(8.5, 6.6))
    plot_errors(axes[0], t, np.column_stack(z), labels=labels, unit="-",
                quantity="modal deflection $z / z_0$", colors=ZETA_COLORS,
                reference=np.column_stack(textbook), reference_label="textbook oscillator")
    keys = ("overshoot", "predicted_overshoot", "predicted_overshoot_loop_zeta")
    measured, book, own = (format_numbers(numbers[k], ".1f", scale=100, unit="%") for k in keys)
    axes[0].set_title(f"overshoot {measured};  textbook {book}\n(textbook with the loop's own "
                      f"modal damping {format_numbers(loop_zeta, '.3f')}: {own})", fontsize=9.5)
    plot_errors(axes[1], t, np.rad2deg(small[0].q - q_d), labels=["$q_1$", "$q_2$", "$q_3$"],
                unit="deg", quantity="$q - q_d$")
    axes[1].set_title(rf"the joints for $\zeta$ = {ZETAS[0]:g}: all in one shape", fontsize=9.5)
    figures.append(save_figure(fig, out, "task09_single_mode.png"))
    return numbers | {"figures": figures}


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
