"""Tests of planar3dof.orientation, each by a route independent of the module's formulas.

Quaternions are compared with scipy.spatial.transform.Rotation (scalar LAST there, so
rolled, and compared up to sign), rotations by pi and near it are built from the exact
formula 2 a a^T - I and from Rodrigues' formula written out here, transforms are checked
against np.linalg.inv, and the planar angle error against the angle of a complex number.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from planar3dof import orientation as ori
from planar3dof.angles import wrap_angle

SKEW_AXIS = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
AXES = {"x": np.eye(3)[0], "y": np.eye(3)[1], "z": np.eye(3)[2], "skew": SKEW_AXIS}


def scipy_quaternion(R):
    """Scalar-first quaternion of R from scipy (which is scalar last)."""
    return np.roll(Rotation.from_matrix(R).as_quat(), 1, axis=-1)


def assert_same_rotation(q, expected, atol=1e-12):
    """q equals expected or -expected (the same rotation), quaternion by quaternion."""
    q, expected = np.atleast_2d(q), np.atleast_2d(expected)
    sign = np.where(np.sum(q * expected, axis=-1, keepdims=True) < 0.0, -1.0, 1.0)
    np.testing.assert_allclose(q, sign * expected, atol=atol, rtol=0)


def rodrigues(axis, theta):
    """Rotation by theta about the unit axis: I + sin(theta) K + (1 - cos(theta)) K^2."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * K @ K


def angle_and_axis(q):
    """Angle in [0, pi] (for eta >= 0) and unit axis of a unit quaternion."""
    s = np.linalg.norm(q[1:])
    return 2.0 * math.atan2(s, q[0]), q[1:] / s


def random_transforms(rng, n):
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    T[:, :3, 3] = rng.normal(size=(n, 3))
    T[:, 3, 3] = 1.0
    return T


# ------------------------------------------------------------ quaternion from matrix


def test_quaternion_from_matrix_agrees_with_scipy_on_random_rotations():
    R = Rotation.random(2000, random_state=np.random.default_rng(1)).as_matrix()
    q = ori.quaternion_from_matrix(R)  # the batch
    assert q.shape == (2000, 4)
    assert np.all(q[:, 0] >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    assert_same_rotation(q, scipy_quaternion(R), atol=1e-14)
    for Ri, qi in zip(R[:50], q[:50]):  # one matrix at a time gives the same
        np.testing.assert_array_equal(ori.quaternion_from_matrix(Ri), qi)


@pytest.mark.parametrize("axis", AXES.values(), ids=AXES.keys())
def test_rotation_by_exactly_pi(axis):
    R = 2.0 * np.outer(axis, axis) - np.eye(3)  # the rotation by pi, without cos/sin rounding
    q = ori.quaternion_from_matrix(R)
    assert q[0] == 0.0
    assert_same_rotation(q, np.concatenate([[0.0], axis]), atol=1e-15)
    assert_same_rotation(q, scipy_quaternion(R), atol=1e-15)
    # of the two signs, the one with the largest component of eps positive
    assert q[1 + np.argmax(np.abs(q[1:]))] > 0.0
    np.testing.assert_allclose(ori.matrix_from_quaternion(q), R, atol=1e-15)


@pytest.mark.parametrize("axis", AXES.values(), ids=AXES.keys())
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rotation_by_pi_minus_1e_9_keeps_full_precision(axis, sign):
    theta = math.pi - 1e-9
    R = rodrigues(sign * axis, theta)
    q = ori.quaternion_from_matrix(R)
    expected = np.concatenate([[math.cos(theta / 2)], math.sin(theta / 2) * sign * axis])
    assert q[0] > 0.0
    np.testing.assert_allclose(q, expected, atol=1e-15, rtol=0)  # eta = 5e-10 to ~1e-15
    assert_same_rotation(q, scipy_quaternion(R), atol=1e-15)
    # eq. (15) as printed takes eta from 1 + trace(R) ~ 1e-18, lost in rounding
    naive_eta = 0.5 * math.sqrt(max(0.0, 1.0 + np.trace(R)))
    assert abs(naive_eta - expected[0]) > 1e-10


def test_identity_and_rotations_about_z():
    np.testing.assert_array_equal(ori.quaternion_from_matrix(np.eye(3)), [1.0, 0.0, 0.0, 0.0])
    for phi in (0.3, -2.0, math.pi, 3.0):
        q = ori.quaternion_from_matrix(ori.rotation_z(phi))
        assert_same_rotation(q, [math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)], atol=1e-15)


# ------------------------------------------------------- matrix, product, conjugate


def test_matrix_from_quaternion_agrees_with_scipy_and_round_trips():
    rng = np.random.default_rng(2)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    R = ori.matrix_from_quaternion(q)
    np.testing.assert_allclose(R, Rotation.from_quat(np.roll(q, -1, axis=1)).as_matrix(),
                               atol=1e-14)
    np.testing.assert_allclose(ori.matrix_from_quaternion(-q), R, atol=1e-15)
    assert_same_rotation(ori.quaternion_from_matrix(R), q, atol=1e-14)
    # matrix -> quaternion -> matrix
    M = Rotation.random(500, random_state=rng).as_matrix()
    np.testing.assert_allclose(ori.matrix_from_quaternion(ori.quaternion_from_matrix(M)), M,
                               atol=1e-14)


def test_product_composes_like_the_matrix_product():
    rng = np.random.default_rng(3)
    Ra = Rotation.random(300, random_state=rng)
    Rb = Rotation.random(300, random_state=rng)
    a, b = scipy_quaternion(Ra.as_matrix()), scipy_quaternion(Rb.as_matrix())
    ab = ori.quaternion_product(a, b)
    np.testing.assert_allclose(ori.matrix_from_quaternion(ab), Ra.as_matrix() @ Rb.as_matrix(),
                               atol=1e-14)
    assert_same_rotation(ab, scipy_quaternion((Ra * Rb).as_matrix()), atol=1e-14)
    # one pair at a time, and i * j = k for the basis quaternions
    np.testing.assert_allclose(ori.quaternion_product(a[0], b[0]), ab[0])
    np.testing.assert_array_equal(ori.quaternion_product([0, 1, 0, 0], [0, 0, 1, 0]),
                                  [0.0, 0.0, 0.0, 1.0])


def test_conjugate_is_the_inverse_rotation():
    R = Rotation.random(200, random_state=np.random.default_rng(4)).as_matrix()
    q = ori.quaternion_from_matrix(R)
    before = q.copy()
    qc = ori.quaternion_conjugate(q)
    np.testing.assert_allclose(ori.matrix_from_quaternion(qc), np.swapaxes(R, 1, 2), atol=1e-14)
    identity = ori.quaternion_product(q, qc)
    np.testing.assert_allclose(identity, np.broadcast_to([1.0, 0.0, 0.0, 0.0], q.shape),
                               atol=1e-15)
    np.testing.assert_array_equal(q, before)  # the input is not modified


# ------------------------------------------------------------------ rotation error


@pytest.mark.parametrize("seed", range(5))
def test_rotation_error_recovers_angle_and_axis_in_the_tcp_frame(seed):
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=rng).as_matrix()
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    for theta in np.concatenate([rng.uniform(0.01, math.pi - 0.01, 5), [1e-6, math.pi - 1e-9]]):
        R_d = R @ rodrigues(axis, theta)  # turn about `axis` given in TCP coordinates
        q = ori.rotation_error(R, R_d)
        angle, found = angle_and_axis(q)
        assert q[0] >= 0.0
        assert angle == pytest.approx(theta, abs=1e-12)
        np.testing.assert_allclose(found, axis, atol=1e-9)
        # the same axis in base coordinates: R eps is along the rotation vector of R_d R^T
        base = Rotation.from_matrix(R_d @ R.T).as_rotvec()
        np.testing.assert_allclose(R @ q[1:], math.sin(theta / 2) * base / theta, atol=1e-9)


@pytest.mark.parametrize("theta", [math.pi + 1e-9, 3.5, 4.5, 6.0, 2 * math.pi - 1e-6])
def test_rotation_error_goes_the_short_way_round(theta):
    rng = np.random.default_rng(7)
    R = Rotation.random(random_state=rng).as_matrix()
    axis = SKEW_AXIS
    q = ori.rotation_error(R, R @ rodrigues(axis, theta))
    angle, found = angle_and_axis(q)
    assert q[0] >= 0.0
    assert angle == pytest.approx(2 * math.pi - theta, abs=1e-9)  # less than pi
    np.testing.assert_allclose(found, -axis, atol=1e-6)  # turning back the other way


def test_small_angle_error_is_half_the_rotation_vector():
    rng = np.random.default_rng(8)
    R = Rotation.random(random_state=rng).as_matrix()
    rotvec = 1e-3 * rng.normal(size=3)  # in TCP coordinates
    q = ori.rotation_error(R, R @ Rotation.from_rotvec(rotvec).as_matrix())
    theta = np.linalg.norm(rotvec)
    np.testing.assert_allclose(2.0 * q[1:], rotvec, atol=theta**3)  # 2 eps = theta a + O(theta^3)


def test_rotation_error_of_batches_broadcasts():
    rng = np.random.default_rng(9)
    R = Rotation.random(6, random_state=rng).as_matrix()
    R_d = Rotation.random(random_state=rng).as_matrix()
    q = ori.rotation_error(R, R_d)
    assert q.shape == (6, 4)
    for Ri, qi in zip(R, q):
        np.testing.assert_allclose(ori.rotation_error(Ri, R_d), qi, atol=1e-15)
        assert_same_rotation(qi, scipy_quaternion(Ri.T @ R_d), atol=1e-14)


# ------------------------------------------------------------- planar pose error

planar_angles = st.one_of(
    st.floats(-10.0, 10.0, allow_nan=False),
    st.sampled_from([0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, math.pi - 1e-12,
                     -math.pi + 1e-12, 3 * math.pi]))
positions = st.floats(-2.0, 2.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(phi=planar_angles, phi_d=planar_angles, x=positions, y=positions, x_d=positions,
       y_d=positions)
def test_planar_pose_error_equals_the_wrapped_difference_and_the_quaternion_angle(
        phi, phi_d, x, y, x_d, y_d):
    e = ori.planar_pose_error([x, y, phi], [x_d, y_d, phi_d])
    dphi = e[2]
    assert -math.pi < dphi <= math.pi
    # (1) the wrapped difference of the angles
    wrapped = wrap_angle(phi_d - phi)
    # (2) 2 atan2(eps3, eta) of the rotation error between the two z-rotations
    q = ori.rotation_error(ori.rotation_z(phi), ori.rotation_z(phi_d))
    assert abs(q[1]) < 1e-15 and abs(q[2]) < 1e-15
    from_quaternion = 2.0 * math.atan2(q[3], q[0])
    # (3) the argument of the unit complex number e^{i phi_d} / e^{i phi}
    from_complex = float(np.angle(np.exp(1j * phi_d) * np.exp(-1j * phi)))
    for other in (wrapped, from_quaternion, from_complex):
        if abs(dphi) < math.pi - 1e-9:
            assert dphi == pytest.approx(other, abs=1e-12)
        else:  # at +-pi rounding may pick either end of the interval: same rotation
            assert abs(wrap_angle(dphi - other)) < 1e-12
    # the position error is x_d - x in base coordinates, which the TCP frame sees rotated
    T = ori.relative_transform(ori.pose_to_transform([x, y, phi]),
                               ori.pose_to_transform([x_d, y_d, phi_d]))
    np.testing.assert_allclose(ori.rotation_z(phi) @ T[:3, 3], [x_d - x, y_d - y, 0.0],
                               atol=1e-12)
    np.testing.assert_allclose(e[:2], [x_d - x, y_d - y], atol=1e-15)


def test_planar_pose_error_of_batches():
    rng = np.random.default_rng(10)
    x, x_d = rng.uniform(-4, 4, (7, 3)), rng.uniform(-4, 4, 3)
    e = ori.planar_pose_error(x, x_d)
    assert e.shape == (7, 3)
    for xi, ei in zip(x, e):
        np.testing.assert_array_equal(ori.planar_pose_error(xi, x_d), ei)


# ---------------------------------------------------------------- transforms


def test_rotation_z_agrees_with_scipy_and_batches():
    phi = np.array([[-3.0, 0.2], [1.0, math.pi]])
    R = ori.rotation_z(phi)
    assert R.shape == (2, 2, 3, 3)
    np.testing.assert_allclose(R.reshape(-1, 3, 3),
                               Rotation.from_euler("z", phi.reshape(-1, 1)).as_matrix(), atol=1e-15)
    assert ori.rotation_z(0.5).shape == (3, 3)


def test_pose_to_transform_places_the_tcp_frame():
    pose = np.array([0.4, -0.7, 2.1])
    T = ori.pose_to_transform(pose)
    # a point 0.3 m along the TCP's x axis lies 0.3 m from the TCP in direction phi
    point = T @ [0.3, 0.0, 0.0, 1.0]
    np.testing.assert_allclose(point, [0.4 + 0.3 * math.cos(2.1), -0.7 + 0.3 * math.sin(2.1),
                                       0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(T @ [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0])  # z stays z
    assert ori.pose_to_transform(np.zeros((5, 3))).shape == (5, 4, 4)


def test_transform_inverse_and_relative_transform_against_linalg_inv():
    rng = np.random.default_rng(11)
    T, T_d = random_transforms(rng, 50), random_transforms(rng, 50)
    inverse = ori.transform_inverse(T)
    np.testing.assert_allclose(inverse, np.linalg.inv(T), atol=1e-13)
    relative = ori.relative_transform(T, T_d)
    np.testing.assert_allclose(relative, np.linalg.inv(T) @ T_d, atol=1e-13)
    np.testing.assert_allclose(T @ relative, T_d, atol=1e-13)  # T_d = T (T^-1 T_d)
    # its rotation is the one rotation_error turns into the quaternion
    for Ti, Tdi, rel in zip(T[:5], T_d[:5], relative[:5]):
        np.testing.assert_allclose(
            ori.rotation_error(Ti[:3, :3], Tdi[:3, :3]),
            ori.quaternion_from_matrix(rel[:3, :3]), atol=1e-14)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(("R", "words"), [
    (np.eye(2), "shape"),
    (np.ones(3), "shape"),
    ("abc", "rotation matrix"),
    (np.diag([1.0, 1.0, np.nan]), "finite"),
    (1.01 * np.eye(3), "orthonormal"),
    (np.diag([1.0, 1.0, -1.0]), "reflection"),
])
def test_bad_rotation_matrices_are_rejected(R, words):
    with pytest.raises(ValueError, match=words):
        ori.quaternion_from_matrix(R)
    with pytest.raises(ValueError, match="R_d"):
        ori.rotation_error(np.eye(3), R)


def test_rotation_matrices_within_tolerance_are_accepted():
    R = rodrigues(SKEW_AXIS, 1.0) * (1.0 + 1e-8)
    np.testing.assert_allclose(ori.quaternion_from_matrix(R),
                               ori.quaternion_from_matrix(rodrigues(SKEW_AXIS, 1.0)), atol=1e-8)


@pytest.mark.parametrize(("q", "words"), [
    ([1.0, 0.0, 0.0], "shape"),
    ([1.0, np.nan, 0.0, 0.0], "finite"),
    ([1.1, 0.0, 0.0, 0.0], "norm"),
    ([0.0, 0.0, 0.0, 0.0], "norm"),
])
def test_bad_quaternions_are_rejected(q, words):
    with pytest.raises(ValueError, match=words):
        ori.matrix_from_quaternion(q)
    with pytest.raises(ValueError, match="b"):
        ori.quaternion_product([1.0, 0.0, 0.0, 0.0], q)


def test_quaternions_within_tolerance_are_normalised():
    q = ori.check_quaternion([1.0 + 1e-8, 0.0, 0.0, 0.0])
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-16)


def test_bad_transforms_and_poses_are_rejected():
    T = np.eye(4)
    T[3, 0] = 0.1
    with pytest.raises(ValueError, match="last row"):
        ori.transform_inverse(T)
    with pytest.raises(ValueError, match="T_d"):
        ori.relative_transform(np.eye(4), np.eye(3))
    with pytest.raises(ValueError, match="rotation part of T"):
        ori.transform_inverse(np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="x_d"):
        ori.planar_pose_error([0.0, 0.0, 0.0], [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="x"):
        ori.pose_to_transform([0.0, 0.0])
    with pytest.raises(ValueError, match="phi"):
        ori.rotation_z(np.nan)
