"""Grader checks of lab section 3.3: inverse kinematics (Tasks 10-12)."""

from __future__ import annotations

import numpy as np

from ...simulate import simulate
from .checks import FunctionCheck, TaskChecks
from .inputs import Ramp, random_arm, regular_angles

__all__ = ["CHECKS"]


def _update_case(rng):
    q = regular_angles(rng)
    J = random_arm(rng).jacobian(q)
    return J, rng.normal(scale=0.2, size=3), float(rng.uniform(0.05, 1.5))


def _reachable_case(rng):
    arm = random_arm(rng)
    q_solution = regular_angles(rng, margin=0.6)
    x_d = arm.forward_kinematics(q_solution)
    return arm, x_d, q_solution + rng.normal(scale=0.25, size=3)


def _solved(solve, arm, x_d, q0):
    """The end point and success of both methods (joint angles wrapped, as the library does)."""
    runs = solve(arm, x_d, q0)
    return {name: {"q": np.angle(np.exp(1j * np.asarray(runs[name].q))),
                   "success": bool(runs[name].success)} for name in ("newton", "gradient")}


def _branch_case(rng):
    arm = random_arm(rng)
    q = regular_angles(rng, margin=0.3)
    x_d = arm.forward_kinematics(q)
    if rng.uniform() < 0.3:  # a pose that is neither closed-form solution
        q = q + rng.normal(scale=0.3, size=3)
    # an iterative method need not wrap its angles: q may be off by whole turns
    return arm, x_d, q + 2.0 * np.pi * rng.integers(-1, 2, 3)


def _path_case(rng):
    poses = np.column_stack([rng.uniform(0.3, 0.9, 4), rng.uniform(-0.5, 0.5, 4),
                             rng.uniform(-1.0, 1.0, 4)])
    return poses, 0.2, float(rng.uniform(0.5, 1.5)), float(rng.uniform(0.1, 0.5)), \
        bool(rng.uniform() < 0.75)


def _path_samples(desired_path, poses, t_start, move, pause, interpolate):
    """``x_d``, ``dx_d`` and ``ddx_d`` of the path at 23 times, each a list over the times."""
    x_d = desired_path(poses, t_start, move, pause, interpolate)
    t_end = t_start + (len(poses) - 1) * (move + pause)
    samples = [tuple(x_d(t)) for t in np.linspace(0.0, t_end + 0.2, 23)]
    for sample in samples:
        if len(sample) != 3:
            raise ValueError(f"the path x_d(t) returned {len(sample)} values, expected three: "
                             "(x_d, dx_d, ddx_d)")
    return tuple([np.asarray(sample[k], dtype=float) for sample in samples] for k in range(3))


def _controller_case(rng):
    arm = random_arm(rng)
    q0 = regular_angles(rng, margin=0.6)
    x0 = arm.forward_kinematics(q0)
    goal = x0 + np.array([0.05, -0.04, 0.1]) * rng.uniform(0.5, 1.0, 3)
    return arm, q0, Ramp(x0, goal, 0.1), bool(rng.uniform() < 0.5)


def _controlled_motion(make_controller, arm, q0, x_d, feedforward):
    result = simulate(arm, make_controller(x_d, feedforward), q0, t_final=0.1,
                      sample_rate=500.0)
    return result.q[-1], result.tau[-1]


CHECKS = {
    10: TaskChecks(functions=(
        FunctionCheck("transpose_update", _update_case, cases=8,
                      hint="a step along the gradient of the squared error, scaled by the gain"),
        FunctionCheck("newton_update", _update_case, cases=8,
                      hint="the step that solves the linearised equation J dq = e, scaled by "
                           "the gain"),
    )),
    11: TaskChecks(functions=(
        FunctionCheck("solve", _reachable_case, call=_solved,
                      name="solve(): both methods from a guess", cases=4, rtol=1e-6, atol=1e-7,
                      output="runs",
                      hint="run both iterative methods with the script's gains and tolerance"),
        FunctionCheck("which_solution", _branch_case, cases=8,
                      hint="compare with both closed-form solutions, angles wrapped"),
    )),
    12: TaskChecks(functions=(
        FunctionCheck("desired_path", _path_case, call=_path_samples,
                      name="desired_path(): x_d, dx_d, ddx_d", cases=4, rtol=1e-9, atol=1e-9,
                      output=("x_d", "dx_d", "ddx_d"),
                      hint="one move (or step) per pair of waypoints, each starting a move plus "
                           "a pause after the last"),
        FunctionCheck("make_controller",
                      lambda rng: _controller_case(rng), call=lambda f, arm, q0, x_d, ff:
                      _controlled_motion(f, arm, q0, x_d, ff),
                      name="make_controller(): 0.1 s of control", cases=3, rtol=1e-6,
                      atol=1e-7, output=("q_end", "tau_end"),
                      hint="the IK block feeds the joint PD with gravity compensation; "
                           "feed-forward only when asked"),
    )),
}
