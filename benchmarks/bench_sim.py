"""Cost of the closed-loop simulation against reference libraries, in the same process.

Run with the installed package:  python benchmarks/bench_sim.py

The loop: 5 s from q_i = [-60, -30, 20] deg under joint PD (Kp = 100 I,
Kd = 20 I) plus gravity compensation on the default arm. Printed, best of
several runs each (this machine's timings are noisy: compare ratios, taken in
the same process, not absolute numbers between runs):

* continuous mode: ``simulate`` (LSODA, rtol 1e-7, atol 1e-9, 501 logged
  samples) against ``solve_ivp`` with the same method, tolerances and output
  grid on a Pinocchio right-hand side (``pin.aba``), (a) with the same
  controller object, given a :class:`RobotState`, and (b) with a controller
  written for Pinocchio (NumPy PD plus ``computeGeneralizedGravity``).
  ``simulate`` also logs the commanded torques, evaluating the controller
  again at every logged sample; (a) is timed bare and with the same log;
* sampled-data mode at 1 kHz: ``simulate`` against a MuJoCo loop with its RK4
  integrator at 1 ms and the same controller called from Python once per step;
  and against the previous design, one ``solve_ivp`` call per hold interval,
  with the largest difference of the joint angles between the two.

Pinocchio (PyPI ``pin``) and MuJoCo (``mujoco``) are optional: a reference
that is not installed is skipped.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from planar3dof import Arm
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.simulate import simulate
from planar3dof.state import RobotState

T_FINAL = 5.0
RATE = 1000.0
Q_I = np.deg2rad([-60.0, -30.0, 20.0])
KP, KD = 100.0, 20.0


def best_times(fns, repeat: int = 11):
    """Best wall time in s and the last result of each callable, the calls interleaved.

    Interleaving makes a ratio of two of them robust to the load of a shared machine
    changing during the benchmark.
    """
    best = [np.inf] * len(fns)
    out = [None] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            start = time.perf_counter()
            out[i] = fn()
            best[i] = min(best[i], time.perf_counter() - start)
    return best, out


def pinocchio_model(arm: Arm):
    """The arm as a Pinocchio model (three revolute z joints), or None without Pinocchio."""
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
    return pin, model, model.createData()


def mujoco_model(arm: Arm):
    """The arm as a MuJoCo model (RK4 at 1 ms, no contacts), or None without MuJoCo."""
    try:
        import mujoco
    except ImportError:
        return None
    p = arm.params
    gravity = -p.g0 * np.asarray(p.e_g)
    bodies, close = "", ""
    for i in range(3):
        about_com = p.I[i] - p.m[i] * p.lc[i] ** 2
        offset = p.l[i - 1] if i else 0.0
        bodies += (f'<body pos="{offset} 0 0"><joint type="hinge" axis="0 0 1" '
                   f'damping="{p.friction[i]}"/><inertial pos="{p.lc[i]} 0 0" mass="{p.m[i]}" '
                   f'diaginertia="{about_com} {about_com} {about_com}"/>')
        close += "</body>"
    xml = (f'<mujoco><option timestep="{1.0 / RATE}" integrator="RK4" '
           f'gravity="{gravity[0]} {gravity[1]} {gravity[2]}"><flag contact="disable"/></option>'
           f"<worldbody>{bodies}{close}</worldbody></mujoco>")
    model = mujoco.MjModel.from_xml_string(xml)
    return mujoco, model, mujoco.MjData(model)


def hold_loop_with_solve_ivp(arm: Arm, controller, n: int) -> np.ndarray:
    """The previous design: one solve_ivp (RK45) call per hold interval, first step = interval."""
    y = np.concatenate([Q_I, np.zeros(3)])
    q_log = np.empty((n, 3))
    for k in range(n):
        t, t_next = k / RATE, (k + 1) / RATE
        q_log[k] = y[:3]
        tau = controller(t, RobotState(arm, y[:3], y[3:], t))

        def rhs(s, u, tau=tau):
            return np.concatenate((u[3:], arm.forward_dynamics(u[:3], u[3:], tau)))

        y = solve_ivp(rhs, (t, t_next), y, method="RK45", rtol=1e-7, atol=1e-9,
                      first_step=t_next - t, t_eval=[t_next]).y[:, -1]
    return q_log


def continuous(arm: Arm, controller) -> None:
    print(f"continuous mode, {T_FINAL:g} s, LSODA rtol 1e-7 atol 1e-9, 501 samples")

    def ours():
        return simulate(arm, controller, Q_I, t_final=T_FINAL)

    ref = pinocchio_model(arm)
    if ref is None:
        (wall,), (r,) = best_times([ours])
        print(f"  simulate {wall * 1e3:.1f} ms, {r.nfev} evaluations "
              "(Pinocchio not installed: reference skipped)")
        return
    pin, model, data = ref
    kf = np.asarray(arm.params.friction)
    y0 = np.concatenate([Q_I, np.zeros(3)])
    t_eval = np.linspace(0.0, T_FINAL, 501)
    Kp, Kd = KP * np.eye(3), KD * np.eye(3)

    def same_controller(t, y):
        q, dq = y[:3], y[3:]
        tau = controller(t, RobotState(arm, q, dq, t))
        return np.concatenate((dq, pin.aba(model, data, q, dq, tau - kf * dq)))

    def native_controller(t, y):
        q, dq = y[:3], y[3:]
        tau = Kp @ -q - Kd @ dq + pin.computeGeneralizedGravity(model, data, q)
        return np.concatenate((dq, pin.aba(model, data, q, dq, tau - kf * dq)))

    def reference(rhs):
        return solve_ivp(rhs, (0.0, T_FINAL), y0, method="LSODA", rtol=1e-7, atol=1e-9,
                         t_eval=t_eval)

    def logged():
        """The same-controller reference, then the torques at the samples, as simulate logs."""
        sol = reference(same_controller)
        sol.tau = np.array([controller(t, RobotState(arm, y[:3], y[3:], t))
                            for t, y in zip(sol.t, sol.y.T)])
        return sol

    labels = ("simulate", "solve_ivp + pin.aba, same controller",
              "solve_ivp + pin.aba, same controller, torques logged",
              "solve_ivp + pin.aba, Pinocchio-native controller")
    walls, results = best_times([ours, lambda: reference(same_controller), logged,
                                 lambda: reference(native_controller)])
    for label, wall, result in zip(labels, walls, results):
        ratio = "" if label == "simulate" else f"   simulate / this = {walls[0] / wall:.2f}"
        print(f"  {label:<53s} {wall * 1e3:6.1f} ms  {result.nfev:5d} evaluations{ratio}")


def sampled(arm: Arm, controller) -> None:
    print(f"\nsampled-data mode, {RATE:g} Hz, {T_FINAL:g} s")
    n = int(T_FINAL * RATE) + 1

    def ours():
        return simulate(arm, controller, Q_I, t_final=T_FINAL, sample_rate=RATE)

    fns = [ours]
    ref = mujoco_model(arm)
    if ref is not None:
        mujoco, model, data = ref

        def mujoco_loop():
            mujoco.mj_resetData(model, data)
            data.qpos[:] = Q_I
            q_log = np.empty((n, 3))
            for k in range(n):
                t = k / RATE
                q_log[k] = data.qpos
                tau = controller(t, RobotState(arm, data.qpos.copy(), data.qvel.copy(), t))
                data.qfrc_applied[:] = tau
                mujoco.mj_step(model, data)
            return q_log

        fns.append(mujoco_loop)
    walls, results = best_times(fns, repeat=7)
    r = results[0]
    print(f"  simulate (built-in RK45 pair)         {walls[0] * 1e3:7.1f} ms  "
          f"{walls[0] / n * 1e6:5.1f} us per sample, {r.nfev} evaluations")
    if ref is None:
        print("  (MuJoCo not installed: reference skipped)")
    else:
        print(f"  MuJoCo RK4 at 1 ms, same controller   {walls[1] * 1e3:7.1f} ms  "
              f"{walls[1] / n * 1e6:5.1f} us per sample   simulate / MuJoCo = "
              f"{walls[0] / walls[1]:.2f}; max |q - q_MuJoCo| = "
              f"{np.abs(r.q - results[1]).max():.2g} rad")
    (old,), (q_old,) = best_times([lambda: hold_loop_with_solve_ivp(arm, controller, n)],
                                  repeat=2)
    print(f"  one solve_ivp call per hold interval  {old * 1e3:7.1f} ms  {old / n * 1e6:5.1f} "
          f"us per sample; max |q - q_solve_ivp| = {np.abs(r.q - q_old).max():.2g} rad")


def main() -> None:
    arm = Arm()
    controller = ControllerSum(g=gravity_compensation, pd=JointPD(KP, KD, np.zeros(3)))
    continuous(arm, controller)
    sampled(arm, controller)


if __name__ == "__main__":
    main()
