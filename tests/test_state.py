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


def test_task_space_quantities_are_cached_and_reuse_the_state(monkeypatch):
    import planar3dof.taskspace as taskspace

    arm = Arm()
    calls = {"mass_matrix": 0, "jacobian": 0, "jacobian_dot": 0, "_operational_space": 0}

    def counted(owner, name):
        original = getattr(owner, name)

        def wrapper(*args, **kwargs):
            calls[name] += 1
            return original(*args, **kwargs)

        monkeypatch.setattr(owner, name, wrapper)

    for name in ("mass_matrix", "jacobian", "jacobian_dot"):
        counted(Arm, name)
    counted(taskspace, "_operational_space")
    s = RobotState(arm, [0.3, 0.9, -0.6], [0.2, -0.1, 0.4])
    assert sum(calls.values()) == 0  # building a state computes nothing
    names = ("J", "dJ", "x", "dx", "Lambda", "Jbar", "J_pinv", "N_mp", "N_dyn",
             "manipulability", "manipulability_gradient")
    for _ in range(2):
        for task in (s.position, s.pose):
            for name in names:
                first = getattr(task, name)
                assert getattr(task, name) is first
    # one M, one J, one dJ for the whole state; one solve for Lambda and Jbar per task
    assert calls == {"mass_matrix": 1, "jacobian": 1, "jacobian_dot": 1, "_operational_space": 2}
    assert s.position is s.position and s.task_state("position") is s.position
    assert s.task_state(s.pose.task) is s.pose
    np.testing.assert_array_equal(s.position.J, s.J[:2])
    np.testing.assert_array_equal(s.pose.dx, s.dx)
    assert np.shares_memory(s.position.J, s.J)  # a view of the state's Jacobian, no copy


def test_batch_states_and_the_velocity_of_each():
    arm = Arm()
    rng = np.random.default_rng(4)
    q, dq = rng.uniform(-2, 2, (6, 3)), rng.uniform(-2, 2, (6, 3))
    batch = RobotState(arm, q, dq)
    for k in range(6):
        np.testing.assert_allclose(batch.dx[k], arm.jacobian(q[k]) @ dq[k], rtol=1e-14)
