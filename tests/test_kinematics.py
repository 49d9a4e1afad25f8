import math

import numpy as np
import pytest
from hypothesis import given, settings

from planar3dof import POSITION, Arm, ArmParams
from strategies import arms, central_difference, joint_angles, joint_rates, link_geometry

FAST = settings(max_examples=40, deadline=None)


@FAST
@given(arm=arms, q=joint_angles)
def test_forward_kinematics_matches_chain_geometry(arm, q):
    _, ends, thetas = link_geometry(arm.params, q)
    np.testing.assert_allclose(arm.forward_kinematics(q), [*ends[-1], thetas[-1]], atol=1e-12)
    np.testing.assert_allclose(arm.joint_positions(q), [[0, 0], *ends], atol=1e-12)


@FAST
@given(arm=arms, q=joint_angles)
def test_jacobian_equals_finite_differences(arm, q):
    np.testing.assert_allclose(arm.jacobian(q),
                               central_difference(arm.forward_kinematics, q), atol=1e-8)


@FAST
@given(arm=arms, q=joint_angles)
def test_jacobian_determinant(arm, q):
    l1, l2, _ = arm.params.l
    assert np.linalg.det(arm.jacobian(q)) == pytest.approx(l1 * l2 * math.sin(q[1]), abs=1e-12)
    assert arm.manipulability(q) == pytest.approx(abs(np.linalg.det(arm.jacobian(q))),
                                                  abs=1e-12)


@FAST
@given(arm=arms, q=joint_angles, dq=joint_rates)
def test_jacobian_dot_equals_derivative_along_motion(arm, q, dq):
    h = 1e-6
    expected = (arm.jacobian(q + h * dq) - arm.jacobian(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(arm.jacobian_dot(q, dq), expected, atol=1e-7)


@FAST
@given(arm=arms, q=joint_angles)
def test_position_manipulability_is_volume_of_translational_jacobian(arm, q):
    Jt = arm.jacobian(q)[:2]
    singular_values = np.linalg.svd(Jt, compute_uv=False)
    assert arm.manipulability(q, task="position") == pytest.approx(np.prod(singular_values),
                                                                   abs=1e-10)


def test_stretched_arm_reaches_sum_of_lengths_and_is_singular():
    arm = Arm(ArmParams(l=(0.7, 0.5, 0.3)))
    np.testing.assert_allclose(arm.forward_kinematics([0.0, 0.0, 0.0]), [1.5, 0.0, 0.0])
    np.testing.assert_allclose(arm.forward_kinematics([math.pi / 2, 0, 0]), [0, 1.5, math.pi / 2],
                               atol=1e-15)
    for q3 in (0.0, 0.8):
        J = arm.jacobian([0.3, 0.0, q3])
        assert np.linalg.matrix_rank(J) == 2
        assert arm.manipulability([0.3, 0.0, q3]) == 0.0
    # the translational Jacobian loses rank only with q2 = q3 = 0 (whole arm on a line)
    assert arm.manipulability([0.3, 0.0, 0.0], task="position") == pytest.approx(0.0, abs=1e-12)
    assert arm.manipulability([0.3, 0.0, 0.8], task="position") > 0.05
    assert arm.manipulability([0.3, 0.0, 0.8], task=POSITION) == arm.manipulability(
        [0.3, 0.0, 0.8], task="position")


def test_folded_arm():
    arm = Arm(ArmParams(l=(0.7, 0.5, 0.3)))
    tcp = arm.forward_kinematics([0.0, math.pi, 0.0])[:2]
    np.testing.assert_allclose(tcp, [0.7 - 0.5 - 0.3, 0.0],
                               atol=1e-15)


def test_batches_match_single_evaluations():
    arm = Arm()
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, (4, 5, 3))
    dq = rng.uniform(-2, 2, (4, 5, 3))
    for name in ("forward_kinematics", "joint_positions", "jacobian", "manipulability"):
        batch = getattr(arm, name)(q)
        single = np.array([[getattr(arm, name)(qi) for qi in row] for row in q])
        np.testing.assert_allclose(batch, single, atol=1e-14, err_msg=name)
    single = np.array([[arm.jacobian_dot(a, b) for a, b in zip(r, s)] for r, s in zip(q, dq)])
    np.testing.assert_allclose(arm.jacobian_dot(q, dq), single, atol=1e-14)
    # broadcasting: one dq for a whole batch of q
    np.testing.assert_allclose(arm.jacobian_dot(q, dq[0, 0]),
                               arm.jacobian_dot(q, np.broadcast_to(dq[0, 0], q.shape)))


@pytest.mark.parametrize("method", ["forward_kinematics", "joint_positions", "jacobian",
                                    "manipulability"])
@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([0.0, 1.0], r"q must have shape \(3,\) or \(\.\.\., 3\), got shape \(2,\)"),
        (np.zeros((3, 4)), r"got shape \(3, 4\)"),
        (1.0, r"got shape \(\)"),
        ([0.0, math.nan, 0.0], "q must be finite"),
        (np.array([[0.0, 0.0, math.inf]] * 2), "q must be finite"),
        (["a", "b", "c"], "q must be real numbers"),
    ],
)
def test_bad_joint_angles_are_rejected(method, q, message):
    with pytest.raises(ValueError, match=message):
        getattr(Arm(), method)(q)


def test_bad_arguments_of_two_argument_methods():
    arm = Arm()
    with pytest.raises(ValueError, match="dq must be finite"):
        arm.jacobian_dot([0, 0, 0], [0, math.nan, 0])
    with pytest.raises(ValueError, match="do not broadcast"):
        arm.jacobian_dot(np.zeros((2, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="task must be"):
        arm.manipulability([0, 0, 0], task="orientation")
    with pytest.raises(ValueError, match="task must be"):
        arm.manipulability([0, 0, 0], task=None)


@FAST
@given(arm=arms, q=joint_angles)
def test_link_points_and_their_jacobians(arm, q):
    _, ends, _ = link_geometry(arm.params, q)
    np.testing.assert_allclose(arm.link_point(q, 1, arm.params.l[1]), ends[1], atol=1e-12)
    np.testing.assert_allclose(arm.link_point(q, 2, arm.params.l[2]),
                               arm.forward_kinematics(q)[:2], atol=1e-12)
    for link in range(3):
        s = 0.4 * arm.params.l[link]
        expected = central_difference(lambda x, link=link, s=s: arm.link_point(x, link, s), q)
        np.testing.assert_allclose(arm.link_point_jacobian(q, link, s), expected, atol=1e-8)


def test_link_point_arguments():
    arm = Arm()
    with pytest.raises(ValueError, match="link must be 0, 1 or 2"):
        arm.link_point([0, 0, 0], 3, 0.1)
    with pytest.raises(ValueError, match="distance must be finite"):
        arm.link_point_jacobian([0, 0, 0], 1, math.nan)
