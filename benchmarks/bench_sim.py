"""Cost of the closed-loop simulation against the integrator's own floor.

Run with the installed package:  python benchmarks/bench_sim.py

The loop: 5 s from q_i = [-60, -30, 20] deg under joint PD (Kp = 100 I,
Kd = 20 I) plus gravity compensation. For each integrator we print the wall
time and the right-hand-side evaluations, next to solve_ivp integrating a
zero right-hand side with the same number of evaluations (forced through
max_step): that is the integrator's own overhead, which our model and
controller should not exceed.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from planar3dof import Arm
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.simulate import simulate

T_FINAL = 5.0


def best_time(fn, repeat: int = 3):
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def zero_rhs_floor(method: str, nfev: int, rtol: float, atol: float):
    """Time of solve_ivp on a zero right-hand side forced to about ``nfev`` evaluations."""
    zero = np.zeros(6)
    steps = max(nfev // (6 if method == "RK45" else 2), 1)
    def run():
        return solve_ivp(lambda t, y: zero, (0.0, T_FINAL), np.ones(6), method=method,
                         rtol=rtol, atol=atol, max_step=T_FINAL / steps,
                         t_eval=np.linspace(0, T_FINAL, 501))
    return best_time(run)


def main() -> None:
    arm = Arm()
    q_i = np.deg2rad([-60.0, -30.0, 20.0])
    controller = ControllerSum(g=gravity_compensation, pd=JointPD(100.0, 20.0, np.zeros(3)))
    print(f"closed loop, {T_FINAL:g} s, PD Kp=100 Kd=20 + gravity compensation")
    print(f"{'integrator':<28s} {'wall [ms]':>9s} {'evals':>7s} {'floor [ms]':>10s} "
          f"{'floor evals':>11s} {'us/eval ours':>12s} {'us/eval floor':>13s}")
    for label, method, rtol, atol in [("RK45, rtol 1e-8", "RK45", 1e-8, 1e-10),
                                      ("LSODA, rtol 1e-8", "LSODA", 1e-8, 1e-10),
                                      ("default (LSODA, rtol 1e-7)", None, 1e-7, 1e-9)]:
        wall, r = best_time(lambda method=method, rtol=rtol, atol=atol: simulate(
            arm, controller, q_i, t_final=T_FINAL, method=method, rtol=rtol, atol=atol))
        floor, f = zero_rhs_floor(method or "LSODA", r.nfev, rtol, atol)
        ours = (wall - floor) / r.nfev * 1e6
        print(f"{label:<28s} {wall * 1e3:9.1f} {r.nfev:7d} {floor * 1e3:10.1f} {f.nfev:11d} "
              f"{ours:12.1f} {floor / f.nfev * 1e6:13.1f}")

    print("\nsampled-data mode, 1 kHz controller, same loop")
    wall, r = best_time(lambda: simulate(arm, controller, q_i, t_final=T_FINAL,
                                         sample_rate=1000.0))
    print(f"  wall {wall * 1e3:.0f} ms, {r.nfev} evaluations, {len(r.t)} samples, "
          f"{wall / len(r.t) * 1e6:.0f} us per sample")


if __name__ == "__main__":
    main()
