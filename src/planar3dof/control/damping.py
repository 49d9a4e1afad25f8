r"""Damping design for a mass-spring system (Problem 2.2.3, Tasks 8-9).

A PD regulator with stiffness :math:`K` acting on a system of inertia :math:`M`
behaves, near the set point and with the velocity terms neglected, like the
linear oscillator

.. math:: M\ddot x + D\dot x + K x = 0 .

Given symmetric positive definite :math:`M` and :math:`K`, this module chooses
the damping matrix :math:`D` so that the oscillator has a prescribed damping
factor :math:`\zeta`. Two designs are offered (see :func:`damping_matrix`):
the *factorization* (square-root matrices, Task 8) and the *double
diagonalization* (simultaneous diagonalization of :math:`M` and :math:`K`).
Nothing here is specific to three joints: the same functions design the
Cartesian damping later, with the Cartesian inertia :math:`\Lambda(q)` in the
place of :math:`M`.

What a design achieved (the modes of the linearised loop, overshoot and
settling time of a step response) is measured with :mod:`planar3dof.analysis`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..validation import count, finite_array, label, symmetric_matrix

__all__ = ["damping_matrix", "DampingDesign", "damping_factors", "symmetric_sqrt",
           "DAMPING_METHODS"]

DAMPING_METHODS = ("factorization", "double_diagonalization")

_EPS = float(np.finfo(float).eps)


def damping_matrix(M, K, zeta, method: str = "factorization") -> np.ndarray:
    r"""Damping matrix that gives :math:`M\ddot x + D\dot x + Kx = 0` the damping factor ``zeta``.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Symmetric positive definite inertia (joint mass matrix :math:`M(q)` in
        kg m^2, or a Cartesian inertia :math:`\Lambda(q)`).
    K : array_like, shape (n, n)
        Symmetric positive definite stiffness, in units of generalised force per
        unit displacement (N m/rad for joints).
    zeta : float or array_like, shape (n,)
        Damping factor(s), finite and non-negative. A single number is the usual
        choice; how ``n`` values are assigned depends on ``method`` (below).
    method : {"factorization", "double_diagonalization"}
        The design rule.

    Returns
    -------
    D : ndarray, shape (n, n)
        Symmetric damping matrix, in the units of ``K`` times seconds.

    Raises
    ------
    ValueError
        If ``M`` or ``K`` is not a finite, square, symmetric, positive definite
        matrix (or their sizes differ), if ``zeta`` is negative, not finite or of
        the wrong length, or if ``method`` is unknown.

    Notes
    -----
    **Factorization** (square-root-matrix design, Task 8). With the
    symmetric positive definite square roots :math:`M = M_1 M_1` and
    :math:`K = K_1 K_1` (from the eigendecompositions, so they are real and
    symmetric),

    .. math:: D = M_1 D_\zeta K_1 + K_1 D_\zeta M_1, \qquad D_\zeta = \mathrm{diag}(\zeta).

    For one degree of freedom this is :math:`d = 2\zeta\sqrt{mk}`. It is exact
    (every mode has damping factor :math:`\zeta_i`) when :math:`M`, :math:`K` and
    :math:`D_\zeta` commute: a single ``zeta`` with :math:`K = kM`, or diagonal
    :math:`M` and :math:`K` (then ``zeta[i]`` belongs to coordinate ``i``).
    Otherwise it is an approximation whose error grows with how far :math:`M`
    and :math:`K` are from commuting. For the default arm with
    :math:`K = \mathrm{diag}(100, 60, 20)` N m/rad and ``zeta = 0.7`` the modal
    damping factors measured over random configurations stay within 0.007 of
    0.7; with other diagonal gains (drawn from 1 to 300 N m/rad) the deviation
    reached 0.09, and for random arms with extreme link parameters 0.13.
    :math:`D` is then not guaranteed to be positive definite: when :math:`M`
    and :math:`K` are far from commuting the sum of the two products can have
    a (small) negative eigenvalue. This happens for real arm inertias too, e.g. a
    stretched arm with unequal links and a diagonal stiffness; the linear
    closed loop then still decays, but the usual energy argument for the
    stability of the nonlinear loop (which needs :math:`D > 0`) no longer
    applies. The design needs no eigenvalue problem coupling :math:`M` and
    :math:`K`, and :math:`K_1` can be computed once.

    **Double diagonalization.** Solve the generalised eigenproblem
    :math:`K v_i = \lambda_i M v_i` with :math:`V^T M V = I`; then
    :math:`Q = V^{-1} = V^T M` satisfies :math:`M = Q^T Q` and
    :math:`K = Q^T \mathrm{diag}(\lambda_i) Q`, and

    .. math:: D = 2\, Q^T \mathrm{diag}\!\left(\zeta_i \sqrt{\lambda_i}\right) Q .

    In the modal coordinates :math:`z = Qx` the oscillator falls apart into
    :math:`\ddot z_i + 2\zeta_i\omega_i\dot z_i + \omega_i^2 z_i = 0` with
    :math:`\omega_i = \sqrt{\lambda_i}`, so it is exact for any :math:`M` and
    :math:`K`, and :math:`D` is positive definite whenever every
    :math:`\zeta_i > 0`. With ``n`` values, ``zeta[i]`` is given to the mode
    with the ``i``-th smallest natural frequency.

    Both rules give the same :math:`D` for a single ``zeta`` when :math:`M` and
    :math:`K` commute.

    Examples
    --------
    >>> float(damping_matrix([[4.0]], [[9.0]], 0.5)[0, 0])  # 2 * 0.5 * sqrt(4 * 9)
    6.0
    """
    M = symmetric_matrix("M", M)
    K = symmetric_matrix("K", K, M.shape[0], like="M")
    return DampingDesign(K, zeta, method, size=M.shape[0])(M)


class DampingDesign:
    r"""A damping rule for a fixed stiffness, applied to a varying inertia: ``D = design(M)``.

    The quasi-stationary controllers (Task 8, and the Cartesian damping later)
    keep :math:`K` and :math:`\zeta` fixed and redesign :math:`D` for the current
    inertia at every evaluation. This object validates :math:`K`, ``zeta`` and
    ``method`` once and, for the factorization, computes :math:`K^{1/2}` once;
    each call then costs one symmetric eigendecomposition. The equations are
    those of :func:`damping_matrix`.

    Parameters
    ----------
    K : array_like, shape (n, n)
        Symmetric positive definite stiffness.
    zeta : float or array_like, shape (n,)
        Damping factor(s), finite and non-negative.
    method : {"factorization", "double_diagonalization"}
        The design rule.
    name : str
        Name of the stiffness in error messages (e.g. ``"Kp"``).
    size : int, optional
        Required size ``n``; by default taken from ``K``.

    Examples
    --------
    >>> design = DampingDesign(np.diag([100.0, 60.0, 20.0]), 0.7)
    >>> design(np.eye(3)).round(3).diagonal().tolist()  # 2 * 0.7 * sqrt(k_i)
    [14.0, 10.844, 6.261]
    """

    def __init__(self, K, zeta, method: str = "factorization", *, name: str = "K",
                 size: int | None = None) -> None:
        if method not in DAMPING_METHODS:
            raise ValueError(f"method must be one of {DAMPING_METHODS}, got {method!r}")
        name = label("name", name)
        K = symmetric_matrix(name, K, size=None if size is None else count("size", size))
        self.K = K
        self.zeta = damping_factors(zeta, K.shape[0])
        self.method = method
        self._K_sqrt = _spd_sqrt(name, K)  # also the positive-definiteness check of K

    def __call__(self, M) -> np.ndarray:
        """Damping matrix ``D`` (n, n) for the symmetric positive definite inertia ``M`` (n, n)."""
        return self._unchecked(symmetric_matrix("M", M, size=self.K.shape[0]))

    def _unchecked(self, M: np.ndarray) -> np.ndarray:
        """:meth:`__call__` for an ``M`` the caller built symmetric, of the right size."""
        if self.method == "factorization":
            return _factorization(_spd_sqrt("M", M), self._K_sqrt, self.zeta)
        return _double_diagonalization(M, self.K, self.zeta)

    def __repr__(self) -> str:
        return (f"DampingDesign(K={self.K.tolist()}, zeta={self.zeta.tolist()}, "
                f"method={self.method!r})")


def damping_factors(zeta, n: int) -> np.ndarray:
    """Damping factors as ``n`` finite, non-negative values (a scalar is repeated).

    Raises ``ValueError`` naming ``zeta`` otherwise.
    """
    n = count("n", n)
    z = finite_array("zeta", zeta, what=f"a number or {n} numbers")
    if z.ndim == 0:
        z = np.full(n, float(z))
    elif z.shape != (n,):
        raise ValueError(f"zeta must be a number or {n} numbers, got shape {z.shape}")
    if (z < 0.0).any():
        raise ValueError(f"zeta must be finite and non-negative, got {z.tolist()}")
    return z


# -- private helpers -------------------------------------------------------------------


def _factorization(M_sqrt: np.ndarray, K_sqrt: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``M1 Dz K1 + K1 Dz M1`` from precomputed symmetric square roots."""
    A = M_sqrt @ (z[:, None] * K_sqrt)
    return A + A.T


def _double_diagonalization(M: np.ndarray, K: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``2 Q^T diag(z sqrt(lambda)) Q`` from the generalised eigenproblem ``K v = lambda M v``."""
    lam, V, info = lapack.dsygvd(K, M)  # lower triangles, as scipy.linalg.eigh; less overhead
    if info > len(lam):  # the factorisation of M failed
        raise ValueError(_not_positive_definite("M", np.linalg.eigvalsh(M).min()))
    if info:
        raise ValueError(f"the eigenvalue solver did not converge for M = {M.tolist()} and "
                         f"K = {K.tolist()}")
    if lam[0] <= _singular_level(lam):
        raise ValueError(_not_positive_definite("K", np.linalg.eigvalsh(K).min()))
    Q = V.T @ M  # = V^-1, because V^T M V = I
    D = 2.0 * Q.T @ ((z * np.sqrt(lam))[:, None] * Q)
    return 0.5 * (D + D.T)


def symmetric_sqrt(A, name: str = "A") -> np.ndarray:
    """The symmetric positive definite square root ``A1`` of a symmetric positive definite ``A``.

    From the eigendecomposition :math:`A = V \\mathrm{diag}(w) V^T`:
    :math:`A_1 = V \\mathrm{diag}(\\sqrt{w}) V^T`, so that :math:`A_1 A_1 = A`.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Symmetric positive definite (an inertia or a stiffness).
    name : str
        What to call ``A`` in an error message.

    Raises
    ------
    ValueError
        Naming ``name``, if ``A`` is not a finite, square, symmetric, positive
        definite matrix.
    """
    return _spd_sqrt(name, symmetric_matrix(label("name", name), A))


def _spd_sqrt(name: str, A: np.ndarray) -> np.ndarray:
    """:func:`symmetric_sqrt` of a checked symmetric matrix (the controllers' fast path).

    LAPACK's ``dsyevd`` (what ``numpy.linalg.eigh`` calls) is called directly, for its
    lower overhead on small matrices: this runs at every controller evaluation.
    """
    w, V, info = lapack.dsyevd(A, compute_v=1, lower=1)
    if info:
        raise ValueError(f"the eigenvalue solver did not converge for {name} = {A.tolist()}")
    if w[0] <= _singular_level(w):
        raise ValueError(_not_positive_definite(name, w[0]))
    return (V * np.sqrt(w)) @ V.T


def _singular_level(eigenvalues: np.ndarray) -> float:
    """Eigenvalues (sorted ascending) at or below this are zero to rounding (or negative)."""
    return len(eigenvalues) * _EPS * max(-float(eigenvalues[0]), float(eigenvalues[-1]))


def _not_positive_definite(name: str, smallest: float) -> str:
    return (f"{name} must be positive definite, but its smallest eigenvalue is {smallest:.3g}"
            " (zero to rounding or negative)")
