"""Task-space layer: each quantity checked against its definition computed another way."""

import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given, settings

from planar3dof import POSE, POSITION, Arm, ArmParams, RobotState, SingularityError, Task
from planar3dof.taskspace import (
    CONDITION_LIMIT,
    as_task,
    manipulability,
    manipulability_gradient,
)
from strategies import arms, central_difference, joint_angles, joint_rates, random_arm

FAST = settings(max_examples=40, deadline=None)
TASKS = (POSITION, POSE)


def regular(arm, q, level=0.05):
    """True if q is well away from the singularities of both tasks."""
    reach = sum(arm.params.l)
    return all(manipulability(arm, q, t) > level * reach**2 / 4 for t in TASKS)


def minimal_motion(J, M, dx):
    """Least-kinetic-energy dq with J dq = dx: particular solution plus the best nullspace part."""
    dq_p = np.linalg.lstsq(J, dx, rcond=None)[0]
    Z = scipy.linalg.null_space(J)
    if Z.shape[1]:
        dq_p = dq_p - Z @ np.linalg.solve(Z.T @ M @ Z, Z.T @ M @ dq_p)
    return dq_p


# -- task parsing -----------------------------------------------------------------------


def test_tasks_parse_from_members_and_names():
    assert as_task("position") is POSITION and as_task(POSITION) is POSITION
    assert as_task("pose") is POSE and as_task(Task.POSE) is POSE
    assert (POSITION.size, POSE.size) == (2, 3)
    J = np.arange(9.0).reshape(3, 3)
    np.testing.assert_array_equal(POSITION.rows(J), J[:2])
    np.testing.assert_array_equal(POSE.coordinates(J[0]), J[0])


@pytest.mark.parametrize("bad", ["orientation", "Pose", "", 2, None, ["pose"], (2, 3)])
def test_unknown_tasks_are_rejected(bad):
    with pytest.raises(ValueError, match=r"task must be POSITION, POSE, 'position' or 'pose'"):
        as_task(bad)


# -- Cartesian inertia and the dynamically consistent inverse ---------------------------


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates)
def test_cartesian_inertia_matches_its_definition(arm, q, dq):
    assume(regular(arm, q))
    state = RobotState(arm, q, dq)
    M_inv = np.linalg.inv(arm.mass_matrix(q))
    for t in TASKS:
        ts = state.task_state(t)
        J = arm.jacobian(q)[: t.size]
        expected = np.linalg.inv(J @ M_inv @ J.T)  # explicit inverses: another route
        np.testing.assert_allclose(ts.Lambda, expected, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(np.linalg.inv(ts.Lambda), J @ M_inv @ J.T, rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(arm.cartesian_mass_matrix(q, t.value), ts.Lambda, rtol=1e-12)
        # the dynamically consistent inverse is a right inverse ...
        np.testing.assert_allclose(J @ ts.Jbar, np.eye(t.size), atol=1e-9)
        # ... and the M-weighted pseudo-inverse: Jbar dx is the least-energy motion
        dx = np.array([0.4, -0.9, 0.7])[: t.size]
        np.testing.assert_allclose(ts.Jbar @ dx, minimal_motion(J, arm.mass_matrix(q), dx),
                                   rtol=1e-8, atol=1e-9)
    # square pose Jacobian: Lambda = J^-T M J^-1
    J_inv = np.linalg.inv(arm.jacobian(q))
    np.testing.assert_allclose(state.pose.Lambda, J_inv.T @ arm.mass_matrix(q) @ J_inv,
                               rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(state.pose.Jbar, J_inv, rtol=1e-9, atol=1e-9)


@FAST
@given(arm=arms, q=joint_angles, dx=joint_rates)
def test_cartesian_inertia_is_the_minimal_kinetic_energy_metric(arm, q, dx):
    assume(regular(arm, q))
    M = arm.mass_matrix(q)
    for t in TASKS:
        J = arm.jacobian(q)[: t.size]
        v = dx[: t.size]
        dq = minimal_motion(J, M, v)  # solved without Lambda
        Lam = arm.cartesian_mass_matrix(q, t)
        assert 0.5 * v @ Lam @ v == pytest.approx(arm.kinetic_energy(q, dq), rel=1e-8)
    # any other motion with the same TCP velocity has more kinetic energy
    J = arm.jacobian(q)[:2]
    other = minimal_motion(J, M, dx[:2]) + 0.3 * scipy.linalg.null_space(J)[:, 0]
    assert arm.kinetic_energy(q, other) > 0.5 * dx[:2] @ arm.cartesian_mass_matrix(
        q, "position") @ dx[:2]


def test_cartesian_mass_matrix_keeps_its_batch_behaviour():
    arm = random_arm(4)
    rng = np.random.default_rng(3)
    q = rng.uniform(0.3, 2.8, (4, 2, 3))  # q2, q3 in (0.3, 2.8): far from singularities
    for t in TASKS:
        batch = arm.cartesian_mass_matrix(q, t)
        assert batch.shape == (4, 2, t.size, t.size)
        single = [[arm.cartesian_mass_matrix(qi, t) for qi in row] for row in q]
        np.testing.assert_allclose(batch, single, rtol=1e-13)


# -- nullspace projectors ---------------------------------------------------------------


@FAST
@given(arm=arms, q=joint_angles, tau0=joint_rates)
def test_projector_identities(arm, q, tau0):
    assume(regular(arm, q))
    ts = RobotState(arm, q, np.zeros(3)).position
    J, M = ts.J, arm.mass_matrix(q)
    np.testing.assert_allclose(ts.J_pinv, np.linalg.pinv(J), atol=1e-10)  # SVD route
    np.testing.assert_allclose(J @ ts.J_pinv, np.eye(2), atol=1e-10)
    for N in (ts.N_mp, ts.N_dyn):
        np.testing.assert_allclose(N @ N, N, atol=1e-9)  # idempotent
        np.testing.assert_allclose(N @ J.T, 0.0, atol=1e-9)  # task torques removed
        assert np.linalg.matrix_rank(N, tol=1e-8) == 1  # one redundant DOF (r = n - m)
    np.testing.assert_allclose(ts.N_mp, ts.N_mp.T, atol=1e-12)
    np.testing.assert_allclose(ts.J_pinv.T @ ts.N_mp, 0.0, atol=1e-9)
    np.testing.assert_allclose(J @ ts.N_mp, 0.0, atol=1e-9)
    np.testing.assert_allclose(J @ np.linalg.solve(M, ts.N_dyn @ tau0), 0.0, atol=1e-9)
    np.testing.assert_allclose(ts.Jbar.T @ ts.N_dyn, 0.0, atol=1e-9)
    # the transpose projects joint velocities onto self-motions (J dq = 0)
    np.testing.assert_allclose(J @ ts.N_dyn.T @ tau0, 0.0, atol=1e-9)


def test_dynamically_consistent_nullspace_torque_does_not_accelerate_the_tcp():
    rng = np.random.default_rng(11)
    for seed in range(5):
        arm = random_arm(seed)
        q = rng.uniform(0.4, 2.5, 3)
        state = RobotState(arm, q, np.zeros(3))
        tau0 = rng.normal(size=3)
        for N, moves in ((state.position.N_dyn, False), (state.position.N_mp, True)):
            # at rest with gravity compensated: M ddq = N tau0; ddx = J ddq (+ dJ dq = 0)
            ddq = arm.forward_dynamics(q, np.zeros(3), N @ tau0 + arm.gravity(q))
            ddx = arm.jacobian(q)[:2] @ ddq
            assert np.linalg.norm(ddq) > 1e-3  # the arm does move in its nullspace
            if moves:
                assert np.linalg.norm(ddx) > 1e-2 * np.linalg.norm(ddq)
            else:
                np.testing.assert_allclose(ddx, 0.0, atol=1e-10)
        # the square pose task leaves no nullspace
        np.testing.assert_allclose(state.pose.N_dyn, 0.0, atol=1e-10)
        np.testing.assert_allclose(state.pose.N_mp, 0.0, atol=1e-10)


# -- manipulability ---------------------------------------------------------------------


@FAST
@given(arm=arms, q=joint_angles)
def test_manipulability_is_the_volume_of_the_task_jacobian(arm, q):
    J = arm.jacobian(q)
    l1, l2, _ = arm.params.l
    assert manipulability(arm, q, POSE) == pytest.approx(abs(np.linalg.det(J)), abs=1e-12)
    assert manipulability(arm, q, POSE) == pytest.approx(l1 * l2 * abs(math.sin(q[1])),
                                                         abs=1e-14)
    assert manipulability(arm, q, POSITION) == pytest.approx(
        math.sqrt(max(np.linalg.det(J[:2] @ J[:2].T), 0.0)), abs=1e-7)


@FAST
@given(arm=arms, q=joint_angles)
def test_manipulability_gradient_equals_finite_differences(arm, q):
    for t in TASKS:
        assume(manipulability(arm, q, t) > 1e-3)
        gradient = manipulability_gradient(arm, q, t)
        expected = central_difference(lambda x, t=t: manipulability(arm, x, t), q)
        np.testing.assert_allclose(gradient, expected, atol=1e-8)
        # and the Jacobian route: dm/dq_i = m tr(J^+ dJ/dq_i), with dJ/dq_i = Jdot(q, e_i)
        J = arm.jacobian(q)[: t.size]
        m = manipulability(arm, q, t)
        traces = [m * np.trace(np.linalg.pinv(J) @ arm.jacobian_dot(q, e)[: t.size])
                  for e in np.eye(3)]
        np.testing.assert_allclose(gradient, traces, atol=1e-9)


def test_manipulability_at_its_kinks_and_in_batches():
    arm = random_arm(2)
    for t, q in ((POSE, [0.4, 0.0, 1.0]), (POSITION, [0.4, 0.0, 0.0])):
        assert manipulability(arm, q, t) == 0.0
        np.testing.assert_array_equal(manipulability_gradient(arm, q, t), 0.0)  # a subgradient
    # sin(pi) is 1.2e-16, not 0: m is tiny but positive, and its gradient is finite
    folded = [0.4, math.pi, 0.0]
    assert manipulability(arm, folded, POSITION) < 1e-15
    assert np.isfinite(manipulability_gradient(arm, folded, POSITION)).all()
    rng = np.random.default_rng(5)
    q = rng.uniform(-3, 3, (3, 4, 3))
    q[0, 0, 1] = 0.0
    for t in TASKS:
        m, g = manipulability(arm, q, t), manipulability_gradient(arm, q, t)
        assert m.shape == (3, 4) and g.shape == (3, 4, 3)
        for index in np.ndindex(3, 4):
            assert m[index] == manipulability(arm, q[index], t)
            np.testing.assert_allclose(g[index], manipulability_gradient(arm, q[index], t),
                                       rtol=1e-15)
    # pose task: the index depends on q2 alone (lab Task 16), with a kink at q2 = 0
    l1, l2, _ = arm.params.l
    np.testing.assert_allclose(manipulability_gradient(arm, [1.0, 0.3, -2.0], POSE),
                               [0.0, l1 * l2 * math.cos(0.3), 0.0], rtol=1e-15)
    np.testing.assert_allclose(manipulability_gradient(arm, [1.0, -0.3, -2.0], POSE),
                               [0.0, -l1 * l2 * math.cos(0.3), 0.0], rtol=1e-15)


# -- singularities ----------------------------------------------------------------------


@pytest.mark.parametrize(("task", "q"), [(POSE, [0.3, 0.0, 0.5]), (POSE, [0.3, math.pi, 0.5]),
                                         (POSITION, [0.0, 0.0, 0.0]),
                                         (POSITION, [1.2, 0.0, 0.0])])
def test_singular_configurations_raise_singularity_error(task, q):
    arm = random_arm(8)
    with pytest.raises(SingularityError, match=r"the Cartesian inertia of the .* task is "
                       r"undefined.*singular at q = \[.*\] deg \(manipulability .*\)") as info:
        arm.cartesian_mass_matrix(q, task)
    assert isinstance(info.value, ValueError)
    np.testing.assert_array_equal(info.value.q, q)
    assert info.value.manipulability == pytest.approx(0.0, abs=1e-12)
    state = RobotState(arm, q, np.zeros(3))
    for name in ("Lambda", "Jbar", "N_dyn", "J_pinv", "N_mp"):
        with pytest.raises(SingularityError):
            getattr(state.task_state(task), name)
    # what does exist at a singularity stays available
    assert state.task_state(task).manipulability == pytest.approx(0.0, abs=1e-12)
    assert np.isfinite(state.task_state(task).manipulability_gradient).all()


def test_the_singular_band_is_thin_and_scale_free():
    """Refused near q2 = 0, accurate just outside; the same for a 1000 times larger arm."""
    base = random_arm(6).params
    for s in (1e-3, 1.0, 1e3):
        arm = Arm(ArmParams(l=[s * v for v in base.l], lc=[s * v for v in base.lc],
                            m=[s * v for v in base.m], I=[s**3 * v for v in base.I]))
        for q2 in (1e-9, -1e-7, 1e-5):
            with pytest.raises(SingularityError):
                arm.cartesian_mass_matrix([0.2, q2, 0.7], POSE)
        for q2 in (2e-3, -2e-3, 0.05):
            q = [0.2, q2, 0.7]
            J_inv = np.linalg.inv(arm.jacobian(q))
            np.testing.assert_allclose(arm.cartesian_mass_matrix(q, POSE),
                                       J_inv.T @ arm.mass_matrix(q) @ J_inv, rtol=1e-6)
        # the position task is regular at q2 = 0 unless q3 = 0 (or pi) as well
        assert np.isfinite(arm.cartesian_mass_matrix([0.2, 0.0, 0.7], POSITION)).all()
        with pytest.raises(SingularityError):
            arm.cartesian_mass_matrix([0.2, 1e-7, -1e-7], POSITION)


def _exact(rows):
    return [[Fraction(v) for v in row] for row in rows]


def _product(A, B):
    return [[sum(a * b for a, b in zip(row, col)) for col in zip(*B)] for row in A]


def _transpose(A):
    return [list(col) for col in zip(*A)]


def _exact_inverse(A):
    """Gauss-Jordan elimination in rational arithmetic (no rounding at all)."""
    n = len(A)
    rows = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(A)]
    for c in range(n):
        pivot = next(r for r in range(c, n) if rows[r][c] != 0)
        rows[c], rows[pivot] = rows[pivot], rows[c]
        rows[c] = [v / rows[c][c] for v in rows[c]]
        for r in range(n):
            if r != c and rows[r][c] != 0:
                rows[r] = [a - rows[r][c] * b for a, b in zip(rows[r], rows[c])]
    return [row[n:] for row in rows]


@pytest.mark.parametrize("task", TASKS)
def test_inverses_near_the_singular_band_match_exact_arithmetic(task):
    """Just outside the refused band Lambda and J+ stay accurate to about eps^(3/4).

    The reference is computed from the same floats of J and M in exact rational arithmetic,
    so the difference is the library's rounding alone. A factorisation of the Gram matrix
    itself (np.linalg.inv of J M^-1 J^T) is off by up to 2e-8 at these configurations.
    """
    rng = np.random.default_rng(11)
    checked = 0
    for seed in range(6):
        arm = random_arm(seed)
        for small in (4e-4, 1e-3, 3e-3):
            q = rng.uniform(-3.0, 3.0, 3)
            q[1] = small * rng.choice([-1.0, 1.0])
            if task is POSITION:  # the position task is singular only with q3 = 0 as well
                q[2] = small * rng.choice([-1.0, 1.0])
            state = RobotState(arm, q, np.zeros(3)).task_state(task)
            try:
                Lam, J_pinv = state.Lambda, state.J_pinv
            except SingularityError:
                continue
            J, M = _exact(state.J.tolist()), _exact(arm.mass_matrix(q).tolist())
            exact_Lam = _exact_inverse(_product(_product(J, _exact_inverse(M)), _transpose(J)))
            exact_pinv = _product(_transpose(J), _exact_inverse(_product(J, _transpose(J))))
            for got, exact in ((Lam, exact_Lam), (J_pinv, exact_pinv)):
                exact = np.array(exact, dtype=float)
                error = np.abs(got - exact).max() / np.abs(exact).max()
                assert error < 1e-11, (q, error)
            checked += 1
    assert checked >= 10  # most configurations lie outside the refused band


def test_a_singular_state_in_a_batch_is_reported_by_its_configuration():
    arm = random_arm(1)
    q = np.tile([0.4, 1.0, -0.6], (2, 3, 1))
    q[1, 2] = [0.9, 0.0, 0.3]
    with pytest.raises(SingularityError, match=r"q = \[51.566, 0.0, 17.189\] deg") as info:
        arm.cartesian_mass_matrix(q, "pose")
    np.testing.assert_array_equal(info.value.q, [0.9, 0.0, 0.3])
    with pytest.raises(SingularityError):
        RobotState(arm, q, np.zeros(3)).pose.J_pinv  # noqa: B018


def test_condition_limit_is_the_documented_value():
    assert CONDITION_LIMIT == pytest.approx(1 / math.sqrt(np.finfo(float).eps))
    assert 6e7 < CONDITION_LIMIT < 7e7


# -- batches ----------------------------------------------------------------------------


def test_task_states_of_a_batch_match_single_states():
    arm = random_arm(12)
    rng = np.random.default_rng(7)
    q = rng.uniform(0.3, 2.8, (5, 3)) * rng.choice([-1, 1], (5, 3))
    dq = rng.uniform(-2, 2, (5, 3))
    batch = RobotState(arm, q, dq)
    names = ("J", "dJ", "x", "dx", "Lambda", "Jbar", "J_pinv", "N_mp", "N_dyn",
             "manipulability", "manipulability_gradient")
    for t in TASKS:
        for name in names:
            values = getattr(batch.task_state(t), name)
            for k in range(5):
                single = getattr(RobotState(arm, q[k], dq[k]).task_state(t), name)
                np.testing.assert_allclose(values[k], single, rtol=1e-12, atol=1e-14,
                                           err_msg=f"{t.name}.{name}")


def test_manipulability_arguments_are_checked():
    with pytest.raises(ValueError, match="arm must be a planar3dof.Arm"):
        manipulability(None, [0.0, 0.5, 0.0])
    with pytest.raises(ValueError, match="q must be finite"):
        manipulability_gradient(Arm(), [0.0, math.nan, 0.0], POSITION)
    with pytest.raises(ValueError, match="task must be"):
        manipulability_gradient(Arm(), [0.0, 0.5, 0.0], "orientation")
