"""Cost of the full Cartesian impedance controller against a Pinocchio version, same process.

Run with the installed package:  python benchmarks/bench_impedance.py

The controller: :class:`planar3dof.control.CartesianImpedance` with an
anisotropic translational stiffness in TCP coordinates, a rotational stiffness,
damping designed from the Cartesian inertia at every call (factorization,
zeta = 0.7), plus gravity compensation, on the default arm. The reference
computes the same law from Pinocchio's quantities (frame placement and
``LOCAL_WORLD_ALIGNED`` frame Jacobian of the TCP, ``crba``, generalised
gravity, ``SE3.actInv`` for the offset, ``pin.Quaternion`` for the rotation
error) with NumPy for the rest. Printed, best of several interleaved runs:

* one controller evaluation at a random state (ours builds a fresh
  :class:`~planar3dof.RobotState`, as the simulation does), and the largest
  torque difference between the two over 200 random states (a cross-check of
  the whole law against an independent rigid-body library);
* a 3 s closed-loop run to a target pose: ``simulate`` (LSODA, rtol 1e-7,
  atol 1e-9, 301 logged samples) against ``solve_ivp`` with the same settings on
  ``pin.aba`` and the Pinocchio controller.

Pinocchio (PyPI ``pin``) is optional: without it only our timings are printed.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from bench_sim import best_times, pinocchio_model
from planar3dof import Arm, RobotState, simulate
from planar3dof.control import CartesianImpedance, ControllerSum, gravity_compensation

Q0 = np.deg2rad([-60.0, -30.0, 20.0])
X_D = np.array([1.2, -0.5, np.deg2rad(-20.0)])  # near q = [10, -70, 40] deg: same elbow as Q0
K_T = np.array([[800.0, 150.0], [150.0, 300.0]])  # N/m, TCP coordinates
K_R = 25.0  # N m/rad
ZETA = 0.7
T_FINAL = 3.0


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def spd_sqrt(A):
    w, V = np.linalg.eigh(A)
    return (V * np.sqrt(w)) @ V.T


def pinocchio_controller(arm: Arm, reference):
    """The same impedance law written on Pinocchio's kinematics and dynamics."""
    pin, model, data = reference
    model = model.copy()
    model.addFrame(pin.Frame("tcp", 3, 0, pin.SE3(np.eye(3), np.array([arm.params.l[2], 0, 0])),
                             pin.FrameType.OP_FRAME))
    data = model.createData()
    tcp = model.getFrameId("tcp")
    c, s = np.cos(X_D[2]), np.sin(X_D[2])
    desired = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
                      np.array([X_D[0], X_D[1], 0.0]))
    K_t = np.zeros((3, 3))
    K_t[:2, :2] = K_T
    K_r = K_R * np.eye(3)
    K_planar = np.diag([0.0, 0.0, K_R])
    K_planar[:2, :2] = K_T
    K_sqrt = spd_sqrt(K_planar)
    rows = [0, 1, 5]  # v_x, v_y, omega_z of the 6-D Jacobian

    def controller(q, dq):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = data.oMf[tcp]
        R = frame.rotation
        J = pin.computeFrameJacobian(model, data, q, tcp, pin.LOCAL_WORLD_ALIGNED)[rows]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        offset = frame.actInv(desired)  # TCP_T_d
        p_hat = offset.translation
        f_hat = K_t @ p_hat
        quat = pin.Quaternion(offset.rotation.T)  # R_d^T R
        eta, eps = quat.w, np.array([quat.x, quat.y, quat.z])
        if eta < 0.0:
            eta, eps = -eta, -eps
        m_hat = np.cross(p_hat, f_hat) - (eta * np.eye(3) - skew(eps)) @ K_r @ (2.0 * eps)
        wrench = np.concatenate([R @ f_hat, R @ m_hat])[rows]
        Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        P = np.eye(3)
        P[:2, :2] = R[:2, :2]
        L_sqrt = spd_sqrt(P.T @ Lam @ P)
        D = P @ (ZETA * (L_sqrt @ K_sqrt + K_sqrt @ L_sqrt)) @ P.T
        return J.T @ (wrench - D @ (J @ dq)) + g

    return controller, (pin, model, data)


def main() -> None:
    arm = Arm()
    ours = ControllerSum(impedance=CartesianImpedance(K_T, K_R, X_D, zeta=ZETA),
                         gravity=gravity_compensation)
    reference = pinocchio_model(arm)
    rng = np.random.default_rng(0)
    states = [(q, rng.uniform(-1, 1, 3)) for q in rng.uniform(-np.pi, np.pi, (200, 3))
              if abs(np.sin(q[1])) > 0.1]
    q, dq = states[0]
    calls = 300

    def ours_calls():
        for _ in range(calls):
            ours(0.0, RobotState(arm, q, dq))

    print("Full Cartesian impedance (damping designed from Lambda), default arm")
    if reference is None:
        (wall,), _ = best_times([ours_calls])
        print(f"  one call: ours {wall / calls * 1e6:6.1f} us   (Pinocchio not installed)")
        return
    theirs, (pin, model, data) = pinocchio_controller(arm, reference)

    def theirs_calls():
        for _ in range(calls):
            theirs(q, dq)

    (w_ours, w_theirs), _ = best_times([ours_calls, theirs_calls])
    difference = max(np.abs(ours(0.0, RobotState(arm, a, b)) - theirs(a, b)).max()
                     for a, b in states)
    print(f"  one call: ours {w_ours / calls * 1e6:6.1f} us, Pinocchio version "
          f"{w_theirs / calls * 1e6:6.1f} us, ours / Pinocchio = {w_ours / w_theirs:.2f}; "
          f"max |tau - tau_pin| = {difference:.2g} N m over {len(states)} states")

    t_eval = np.linspace(0.0, T_FINAL, 301)
    friction = np.asarray(arm.params.friction)

    def rhs(t, y):
        q_, dq_ = y[:3], y[3:]
        tau = theirs(q_, dq_) - friction * dq_
        return np.concatenate([dq_, pin.aba(model, data, q_, dq_, tau)])

    def simulate_ours():
        return simulate(arm, ours, Q0, t_final=T_FINAL, t_eval=t_eval, method="LSODA",
                        rtol=1e-7, atol=1e-9)

    def simulate_theirs():
        return solve_ivp(rhs, (0.0, T_FINAL), np.concatenate([Q0, np.zeros(3)]), method="LSODA",
                         t_eval=t_eval, rtol=1e-7, atol=1e-9)

    (w_ours, w_theirs), (r_ours, r_theirs) = best_times([simulate_ours, simulate_theirs], 5)
    print(f"  3 s closed loop: simulate {w_ours * 1e3:6.1f} ms, solve_ivp + pin.aba + "
          f"Pinocchio controller {w_theirs * 1e3:6.1f} ms, ratio {w_ours / w_theirs:.2f}; "
          f"max |q - q_pin| = {np.abs(r_ours.q - r_theirs.y[:3].T).max():.2g} rad, "
          f"final TCP error {np.abs(r_ours.x[-1] - X_D).max():.2g}")


if __name__ == "__main__":
    main()
