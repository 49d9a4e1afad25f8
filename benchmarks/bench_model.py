"""Time the model's hot calls for one state and for a batch of 10^5 states.

Run with the installed package:  python benchmarks/bench_model.py

If Pinocchio (PyPI package ``pin``) is importable, its forward dynamics (ABA)
for the same planar arm is timed too, as the compiled reference.
"""

from __future__ import annotations

import timeit

import numpy as np

from planar3dof import Arm


def per_call_us(fn, number: int) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=15))
    return best / number * 1e6


def pinocchio_forward_dynamics(arm: Arm):
    """A callable running Pinocchio's ABA on the same arm, or None without Pinocchio."""
    try:
        import pinocchio as pin
    except ImportError:
        return None
    p = arm.params
    model = pin.Model()
    parent = 0
    for i in range(3):
        placement = pin.SE3(np.eye(3), np.array([p.l[i - 1] if i else 0.0, 0.0, 0.0]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        about_com = p.I[i] - p.m[i] * p.lc[i] ** 2
        inertia = pin.Inertia(p.m[i], np.array([p.lc[i], 0.0, 0.0]),
                              np.diag([about_com, about_com, about_com]))
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    model.gravity.linear = -p.g0 * np.asarray(p.e_g)
    data = model.createData()
    kf = np.asarray(p.friction)

    def fd(q, dq, tau):
        return pin.aba(model, data, q, dq, tau - kf * dq)

    return fd


def main() -> None:
    arm = Arm()
    rng = np.random.default_rng(0)
    q, dq, tau = rng.uniform(-2, 2, (3, 3))
    Q, dQ, T = rng.uniform(-2, 2, (3, 100_000, 3))

    print("one state (us per call, best of 15 runs)")
    calls = {
        "forward_dynamics": lambda: arm.forward_dynamics(q, dq, tau),
        "mass_matrix": lambda: arm.mass_matrix(q),
        "coriolis_matrix": lambda: arm.coriolis_matrix(q, dq),
        "gravity": lambda: arm.gravity(q),
        "jacobian": lambda: arm.jacobian(q),
        "forward_kinematics": lambda: arm.forward_kinematics(q),
    }
    for name, fn in calls.items():
        print(f"  {name:<22s} {per_call_us(fn, 5_000):7.2f}")
    reference = pinocchio_forward_dynamics(arm)
    if reference is not None:
        assert np.allclose(reference(q, dq, tau), arm.forward_dynamics(q, dq, tau))
        print(f"  {'pinocchio aba':<22s} {per_call_us(lambda: reference(q, dq, tau), 5_000):7.2f}"
              "   (compiled reference, same arm, same result)")
    else:
        print("  (pinocchio not installed: 'pip install pin' to time the compiled reference)")

    print("batch of 100000 states (ms per call, best of 5)")
    batch = {
        "forward_dynamics": lambda: arm.forward_dynamics(Q, dQ, T),
        "mass_matrix": lambda: arm.mass_matrix(Q),
        "coriolis_matrix": lambda: arm.coriolis_matrix(Q, dQ),
        "gravity": lambda: arm.gravity(Q),
        "jacobian": lambda: arm.jacobian(Q),
    }
    for name, fn in batch.items():
        print(f"  {name:<22s} {per_call_us(fn, 3) / 1000:7.2f}")


if __name__ == "__main__":
    main()
