"""Time the model's hot calls for one state and for a batch of 10^5 states.

Run with the installed package:  python benchmarks/bench_model.py

If Pinocchio (PyPI package ``pin``) is importable, its forward dynamics (ABA)
for the same planar arm is timed too, called directly, as the compiled reference
(``forward_dynamics`` also adds the joint friction, which Pinocchio's model lacks).
"""

from __future__ import annotations

import timeit

import numpy as np

from planar3dof import Arm


def per_call_us(fn, number: int, repeat: int = 15) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=repeat))
    return best / number * 1e6


def pinocchio_aba(arm: Arm):
    """Pinocchio's ABA on the same arm, called directly, or None without Pinocchio.

    Returns ``(aba, check)``: ``aba(q, dq, tau)`` is the bare compiled call (Pinocchio's
    model has no joint friction); ``check(q, dq, tau)`` adds the friction torque so that
    its result can be compared with ``Arm.forward_dynamics``.
    """
    try:
        import pinocchio as pin
    except ImportError:
        return None
    from bench_sim import pinocchio_model

    _, model, data = pinocchio_model(arm)
    kf = np.asarray(arm.params.friction)

    def aba(q, dq, tau):
        return pin.aba(model, data, q, dq, tau)

    def check(q, dq, tau):
        return pin.aba(model, data, q, dq, tau - kf * dq)

    return aba, check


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
    reference = pinocchio_aba(arm)
    if reference is not None:
        aba, check = reference
        assert np.allclose(check(q, dq, tau), arm.forward_dynamics(q, dq, tau))
        # interleaved, so that both see the same load on a shared machine
        ours, theirs = np.inf, np.inf
        for _ in range(30):
            ours = min(ours, per_call_us(lambda: arm.forward_dynamics(q, dq, tau), 20_000, 1))
            theirs = min(theirs, per_call_us(lambda: aba(q, dq, tau), 20_000, 1))
        print(f"  {'pinocchio aba':<22s} {theirs:7.2f}   (compiled reference called directly, "
              f"same arm; forward_dynamics / aba = {ours / theirs:.2f})")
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
