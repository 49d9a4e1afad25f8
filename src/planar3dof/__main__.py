"""``python -m planar3dof``: print the model at the default pose of the lab's Task 2."""

import numpy as np

from planar3dof import Arm


def main() -> None:
    arm = Arm()
    q = np.deg2rad([-60.0, -30.0, 20.0])  # q_i of Task 2
    np.set_printoptions(precision=4, suppress=True)
    print(arm)
    print(f"q = {np.rad2deg(q)} deg")
    print("x = f(q) [m, m, rad]:", arm.forward_kinematics(q))
    print("J(q):\n", arm.jacobian(q))
    print("M(q) [kg m^2]:\n", arm.mass_matrix(q))
    print("g(q) [N m]:", arm.gravity(q))
    print("ddq with tau = 0 [rad/s^2]:", arm.forward_dynamics(q, np.zeros(3), np.zeros(3)))


if __name__ == "__main__":
    main()
