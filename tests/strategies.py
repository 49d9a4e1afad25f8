"""Random inputs and independent reference computations for the tests: the one home.

Random inputs, for every test (library, theory and solution tests alike):

* hypothesis strategies: :data:`arms` (from :func:`arm_params`), :data:`joint_angles`,
  :data:`joint_rates`;
* seeded generators: :func:`random_arm`, :func:`random_spd`, :func:`regular_angles`,
  :func:`random_state`.

The arms are deliberately asymmetric (unequal links, masses, centres of mass and
inertias), so that a formula with two indices swapped or a term missing shows,
where the lab's symmetric default arm would hide it.

The grader has its own generators (``planar3dof.course.grading.inputs``); they are
not shared with these on purpose: the graded reference values depend on the exact
draws the grader makes, and the library's tests should not depend on the course wing.

The reference functions here are written from the geometry of the arm (link
end points and centres of mass), not from the closed-form model, so that the
tests compare two independent routes.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from hypothesis import strategies as st

from planar3dof import Arm, ArmParams, RobotState

angles = st.floats(-math.pi, math.pi, allow_nan=False)
rates = st.floats(-3.0, 3.0, allow_nan=False)
joint_angles = st.tuples(angles, angles, angles).map(np.array)
joint_rates = st.tuples(rates, rates, rates).map(np.array)


@st.composite
def arm_params(draw, friction=True):
    """Random, unequal link lengths, masses, centre-of-mass offsets and inertias."""
    l = [draw(st.floats(0.2, 1.2)) for _ in range(3)]
    lc = [draw(st.floats(0.1, 0.9)) * li for li in l]
    m = [draw(st.floats(0.3, 5.0)) for _ in range(3)]
    inertia = [mi * lci**2 + mi * li**2 * draw(st.floats(0.005, 0.3))
               for mi, lci, li in zip(m, lc, l)]
    tilt = draw(st.floats(-0.5, 0.5))
    e_g = (math.sin(tilt), math.cos(tilt), 0.0)
    kf = [draw(st.floats(0.0, 0.5)) for _ in range(3)] if friction else [0.0] * 3
    return ArmParams(l=l, lc=lc, m=m, I=inertia, g0=draw(st.floats(1.0, 12.0)),
                     e_g=e_g, friction=kf)


arms = arm_params().map(Arm)


def random_arm(seed: int | np.random.Generator, friction=(0.0, 0.0, 0.0)) -> Arm:
    """A seeded arm with unequal parameters (for tests that need no hypothesis).

    Links of 0.3-0.9 m, centres of mass at 20-80 % of each link, masses of
    0.5-4 kg and inertias about the joint of ``m lc^2`` plus 1-20 % of ``m l^2``.

    Parameters
    ----------
    seed : int or numpy.random.Generator
        A seed gives the same arm every time; a generator is drawn from (and
        advanced), for tests that draw the arm and the rest from one stream.
    friction : 3 floats, default no friction
        Viscous friction coefficients in N m s/rad, e.g. ``rng.uniform(0.05, 0.3, 3)``.
    """
    rng = np.random.default_rng(seed)
    l = rng.uniform(0.3, 0.9, 3)
    lc = rng.uniform(0.2, 0.8, 3) * l
    m = rng.uniform(0.5, 4.0, 3)
    inertia = m * lc**2 + m * l**2 * rng.uniform(0.01, 0.2, 3)
    return Arm(ArmParams(l=l, lc=lc, m=m, I=inertia, friction=friction))


def random_spd(rng, n=3, condition=100.0, scale=1.0, rank=None):
    """A full (not diagonal) random SPD matrix ``Q diag(w) Q^T`` with ``Q`` a random rotation.

    The eigenvalues ``w`` are log-uniform in ``[scale, scale * condition]``. With
    ``rank`` given, only the ``rank`` largest are kept and the others are zero: a
    positive semidefinite matrix (e.g. a damping that acts along one direction only).
    """
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    w = scale * np.exp(rng.uniform(0.0, math.log(condition), n))
    if rank is not None:
        w = np.where(np.argsort(np.argsort(-w)) < rank, w, 0.0)
    return (Q * w) @ Q.T


def regular_angles(rng, margin=0.35):
    """Joint angles in rad, uniform, with ``|q2|`` in ``[margin, pi - margin]``.

    Away from the elbow singularities ``q2 = 0`` and ``q2 = pi``, where the
    translational Jacobian loses rank; ``q1`` and ``q3`` are uniform in ``[-pi, pi)``.
    """
    q = rng.uniform(-math.pi, math.pi, 3)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(margin, math.pi - margin)
    return q


def random_state(seed, arm=None, *, margin=0.35, speed=2.0) -> RobotState:
    """A state of ``arm`` at :func:`regular_angles`, rates uniform in ``[-speed, speed]`` rad/s.

    ``seed`` (an int or a generator) drives the angles and rates; ``arm`` defaults
    to a :func:`random_arm` drawn from the same stream.
    """
    rng = np.random.default_rng(seed)
    arm = random_arm(rng) if arm is None else arm
    q = regular_angles(rng, margin)
    return RobotState(arm, q, rng.uniform(-speed, speed, 3))


def link_geometry(params: ArmParams, q):
    """Centres of mass, link end points and absolute link angles, by walking the chain."""
    base = np.zeros(2)
    theta = 0.0
    coms, ends, thetas = [], [], []
    for i in range(3):
        theta = theta + q[i]
        u = np.array([math.cos(theta), math.sin(theta)])
        coms.append(base + params.lc[i] * u)
        base = base + params.l[i] * u
        ends.append(base)
        thetas.append(theta)
    return coms, ends, thetas


def kinetic_energy_from_links(params: ArmParams, q, dq, h=1e-6):
    """Sum of translational and rotational energies of the links (velocities by differences)."""
    plus, _, _ = link_geometry(params, q + h * dq)
    minus, _, _ = link_geometry(params, q - h * dq)
    T = 0.0
    omega = 0.0
    for i in range(3):
        v = (plus[i] - minus[i]) / (2 * h)
        omega += dq[i]
        inertia_com = params.I[i] - params.m[i] * params.lc[i] ** 2
        T += 0.5 * params.m[i] * v @ v + 0.5 * inertia_com * omega**2
    return T


def mass_matrix_from_links(params: ArmParams, q):
    """M recovered from the link kinetic energy by polarisation: T(e_j + e_k) - T(e_j) - T(e_k)."""
    e = np.eye(3)
    M = np.empty((3, 3))
    for j in range(3):
        for k in range(3):
            M[j, k] = (kinetic_energy_from_links(params, q, e[j] + e[k])
                       - kinetic_energy_from_links(params, q, e[j])
                       - kinetic_energy_from_links(params, q, e[k]))
    return M


def potential_from_heights(params: ArmParams, q):
    """g0 * sum m_i * (e_g . p_ci): potential energy from the heights of the centres of mass."""
    coms, _, _ = link_geometry(params, q)
    e = np.asarray(params.e_g[:2])
    return params.g0 * sum(mi * (e @ c) for mi, c in zip(params.m, coms))


def central_difference(f, x, h=1e-6):
    """Columns d f / d x_i by central differences (f returns an array)."""
    cols = []
    for i in range(len(x)):
        dx = np.zeros_like(x)
        dx[i] = h
        cols.append((np.asarray(f(x + dx)) - np.asarray(f(x - dx))) / (2 * h))
    return np.stack(cols, axis=-1)


def mass_matrix_rate(arm: Arm, q, dq, h=1e-6):
    """dM/dt along dq by central differences."""
    return (arm.mass_matrix(q + h * dq) - arm.mass_matrix(q - h * dq)) / (2 * h)


def coriolis_vector_from_lagrange(arm: Arm, q, dq, h=1e-6):
    """Euler-Lagrange velocity terms sum_ij (dM_kj/dq_i - 1/2 dM_ij/dq_k) dq_i dq_j from dM/dq."""
    dM = [(arm.mass_matrix(q + h * e) - arm.mass_matrix(q - h * e)) / (2 * h) for e in np.eye(3)]
    c = np.zeros(3)
    for k in range(3):
        for i in range(3):
            for j in range(3):
                c[k] += (dM[i][k, j] - 0.5 * dM[k][i, j]) * dq[i] * dq[j]
    return c


def oscillator_modes(M, D, K):
    """Modes of M x'' + D x' + K x = 0 from the generalised eigenproblem of its pencil.

    The eigenvalues s solve [[0, I], [-K, -D]] w = s [[I, 0], [0, M]] w (scipy.linalg.eig,
    no inverse of M is formed). Returns ``(omega, zeta, s)``: |s| and -Re(s)/|s| of the
    oscillating modes (one per conjugate pair, Im s > 0), sorted by omega, and all 2n
    eigenvalues sorted by real part. Undamped natural frequencies: ``D = 0``.
    """
    M, D, K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, D, K))
    n = len(M)
    zero, one = np.zeros((n, n)), np.eye(n)
    s = scipy.linalg.eigvals(np.block([[zero, one], [-K, -D]]), np.block([[one, zero], [zero, M]]))
    upper = s[s.imag > 1e-9 * np.abs(s)]
    upper = upper[np.argsort(np.abs(upper))]
    return np.abs(upper), -upper.real / np.abs(upper), s[np.argsort(s.real)]
