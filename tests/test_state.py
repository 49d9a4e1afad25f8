import numpy as np

from planar3dof import Arm
from planar3dof.state import RobotState


def test_state_quantities_are_the_models_and_computed_once(monkeypatch):
    arm = Arm()
    q, dq = np.array([0.1, -0.4, 0.8]), np.array([0.5, 0.2, -0.3])
    calls = []
    original = Arm.mass_matrix
    monkeypatch.setattr(Arm, "mass_matrix", lambda self, q: calls.append(1) or original(self, q))
    s = RobotState(arm, q, dq, t=0.25)
    np.testing.assert_array_equal(s.M, original(arm, q))
    s.M  # noqa: B018 (second access must come from the cache)
    assert len(calls) == 1
    np.testing.assert_allclose(s.dx, arm.jacobian(q) @ dq)
    np.testing.assert_allclose(s.x, arm.forward_kinematics(q))
    np.testing.assert_allclose(s.C, arm.coriolis_matrix(q, dq))
    np.testing.assert_allclose(s.dJ, arm.jacobian_dot(q, dq))
    np.testing.assert_allclose(s.g, arm.gravity(q))
    assert "t=0.25" in repr(s)
