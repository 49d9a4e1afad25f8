"""Tasks 10-12: the IK loops and their gains, two initial guesses, the IK block in the loop."""

import math

import numpy as np
import pytest

from planar3dof import Arm, ik
from planar3dof.angles import wrap_angle

X_D = np.array([0.93, 0.19, np.deg2rad(35.0)])


def reaches(arm, q_deg, x_d, atol):
    x = arm.forward_kinematics(np.deg2rad(q_deg))
    position_ok = np.allclose(x[:2], x_d[:2], rtol=0.0, atol=atol)
    return position_ok and abs(wrap_angle(x[2] - x_d[2])) <= atol


# ------------------------------------------------------------------------ Task 10


def test_task10_measured_gain_limits_agree_with_the_analytic_bounds(run_task):
    r = run_task(10)
    # the largest converging gain of the sweep lies within one step below the bound
    for method in ("gradient", "newton"):
        measured, bound = r[f"{method}_measured_limit"], r[f"{method}_analytic_bound"]
        assert measured <= bound <= measured + r[f"{method}_sweep_step"] + 1e-12, method
    assert r["newton_analytic_bound"] == 2.0
    # the gradient bound is 2 / lambda_max(J^T J) at a true solution of the pose
    arm = Arm()
    q_star = np.deg2rad(r["gradient_solution_deg"])
    assert reaches(arm, r["gradient_solution_deg"], X_D, 1e-8)
    J = arm.jacobian(q_star)
    assert r["gradient_analytic_bound"] == pytest.approx(2 / np.linalg.eigvalsh(J.T @ J)[-1],
                                                         rel=1e-6)
    # the bound at the start is only an estimate: here it is lower than the true one
    assert r["gradient_bound_at_start"] < r["gradient_analytic_bound"]
    assert r["gradient_safe_gain"] < r["gradient_bound_at_start"]
    # Newton is fastest at K = 1 (quadratic), in a handful of iterations
    assert (r["newton_gain_of_fewest"], r["newton_fewest_iterations"]) == (1.0, 7)
    assert r["gradient_fewest_iterations"] > 100


@pytest.mark.parametrize("seed", range(4))
def test_task10_loop_reproduces_the_library_solvers_error_histories(task10, seed):
    """The script's loop with its update laws against ik.newton and ik.gradient, step by step."""
    rng = np.random.default_rng(50 + seed)
    arm = Arm()
    q_star = rng.uniform(-math.pi, math.pi, 3)
    q_star[1] = rng.choice([-1, 1]) * rng.uniform(0.5, 2.5)
    x_d = arm.forward_kinematics(q_star)
    q0 = q_star + rng.uniform(-0.3, 0.3, 3)
    runs = ((task10.newton_update, ik.newton, 1.0, 100),
            (task10.transpose_update, ik.gradient, 0.3, task10.GRADIENT_MAX_ITER))
    for update, solver, gain, max_iter in runs:
        mine = task10.run_loop(arm, x_d, q0, update, gain, max_iter=max_iter)
        theirs = solver(arm, x_d, q0, gain=gain, tol=task10.TOL, max_iter=max_iter)
        assert mine.converged == theirs.success
        assert mine.iterations == theirs.iterations
        np.testing.assert_allclose(mine.errors, theirs.errors, rtol=0.0, atol=1e-12)
    # and on the task's own target and guess
    x_d = np.array([*task10.X_D, np.deg2rad(task10.PHI_D_DEG)])
    q0 = np.deg2rad(task10.Q0_DEG)
    mine = task10.run_loop(arm, x_d, q0, task10.newton_update, 1.0)
    theirs = ik.newton(arm, x_d, q0, gain=1.0, tol=task10.TOL)
    assert mine.iterations == theirs.iterations == 7
    np.testing.assert_allclose(mine.errors, theirs.errors, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_task10_update_laws_equal_the_library_steps(task10, seed):
    rng = np.random.default_rng(seed)
    arm = Arm()
    q_star = rng.uniform(-math.pi, math.pi, 3)
    q_star[1] = rng.choice([-1, 1]) * rng.uniform(0.5, 2.5)
    x_d = arm.forward_kinematics(q_star)
    q0 = q_star + rng.uniform(-0.3, 0.3, 3)
    gain = rng.uniform(0.1, 0.9)
    J, e = arm.jacobian(q0), ik.pose_error(arm, x_d, q0)
    for update, solver in ((task10.transpose_update, ik.gradient),
                           (task10.newton_update, ik.newton)):
        library = solver(arm, x_d, q0, gain=gain, max_iter=1)
        np.testing.assert_allclose(ik.pose_error(arm, x_d, q0 + update(J, e, gain)),
                                   library.errors[1], atol=1e-12)
    # and each law is what it claims: descent along -grad H, and a solve of J dq = K e
    h = 1e-6

    def cost(q):
        err = ik.pose_error(arm, x_d, q)
        return 0.5 * err @ err

    grad = np.array([(cost(q0 + h * u) - cost(q0 - h * u)) / (2 * h) for u in np.eye(3)])
    np.testing.assert_allclose(task10.transpose_update(J, e, gain), -gain * grad, atol=1e-7)
    np.testing.assert_allclose(J @ task10.newton_update(J, e, gain), gain * e, atol=1e-12)


# ------------------------------------------------------------------------ Task 11


def test_task11_regular_guess_converges_to_true_solutions(run_task):
    r = run_task(11)
    arm = Arm()
    up, down = ik.solutions(arm, X_D)
    np.testing.assert_allclose(r["solutions_deg"]["elbow up"], np.rad2deg(up), atol=1e-5)
    np.testing.assert_allclose(r["solutions_deg"]["elbow down"], np.rad2deg(down), atol=1e-5)
    case = {method: r["cases"][f"{method}, guess 1"] for method in ("newton", "gradient")}
    for method in ("newton", "gradient"):
        c = case[method]
        assert c["success"] and c["finite"] and c["final_error"] < 1e-9
        assert reaches(arm, c["q_deg"], X_D, 1e-8)  # f(q) = x_d
        assert c["solution"] in ("elbow up", "elbow down")
        assert np.allclose(wrap_angle(np.deg2rad(c["q_deg"]) - np.deg2rad(
            r["solutions_deg"][c["solution"]])), 0.0, atol=1e-6)
    # Newton's first full step crosses to the other branch; the gradient method does not
    assert case["newton"]["solution"] == "elbow down"
    assert case["gradient"]["solution"] == "elbow up"
    assert case["newton"]["iterations"] < 10 < 100 < case["gradient"]["iterations"]


def test_task11_singular_guess_is_reported_honestly(run_task):
    r = run_task(11)
    newton = r["cases"]["newton, guess 2 (q2 = 0)"]
    assert not newton["success"] and newton["iterations"] == 0
    assert newton["status"] == "singular Jacobian"
    assert newton["finite"] and newton["solution"] is None
    np.testing.assert_allclose(newton["q_deg"], [10.0, 0.0, 45.0], atol=1e-9)  # unchanged
    # its error is the error of the guess, no NaN
    guess_error = np.linalg.norm(ik.pose_error(Arm(), X_D, np.deg2rad([10.0, 0.0, 45.0])))
    assert newton["final_error"] == pytest.approx(guess_error)
    gradient = r["cases"]["gradient, guess 2 (q2 = 0)"]
    assert gradient["success"] and gradient["final_error"] < 1e-9
    assert reaches(Arm(), gradient["q_deg"], X_D, 1e-8)
    assert r["damped_least_squares_from_guess_2"]["success"]


# ------------------------------------------------------------------------ Task 12


def test_task12_interpolated_target_is_tracked_and_the_step_is_not(run_task):
    r = run_task(12)
    smooth, jump = r["cases"]["minimum jerk"], r["cases"]["step"]
    for case in (smooth, jump):
        assert case["success"] and case["finite"]
    # with interpolation: small tracking error, on one branch, every IK call converged
    move = np.linalg.norm(np.subtract(r["waypoints"][1][:2], r["waypoints"][0][:2]))
    assert smooth["max_position_error"] < 0.1 * move
    assert smooth["final_position_error"] < 1e-3
    assert smooth["branch_changes"] == 0 and smooth["ik_failures"] == 0
    assert smooth["ik_max_iterations"] <= 5
    # a step of x_d: far larger torques, q_d jumps between the branches
    assert jump["peak_torque"] > 5 * smooth["peak_torque"]
    assert jump["branch_changes"] > 0
    assert jump["max_position_error"] > 5 * smooth["max_position_error"]
    assert r["elbow_of_start"] == "elbow up"
