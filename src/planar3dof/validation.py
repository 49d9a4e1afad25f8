"""Input checks shared by the whole library: one place, one wording.

Every public function checks its arguments with these helpers and raises a
``ValueError`` that names the argument and says what was expected, instead of
letting a wrong shape, NaN or inf travel into NumPy. Each helper returns the
value in the form the caller computes with (a float, an int, an ndarray).

The model's hot path (:mod:`planar3dof._arrays`) keeps its own float-tuple
check for speed; :func:`joint_vector` builds on it.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable

import numpy as np

from ._arrays import as_float, checked
from .params import ArmParams

__all__ = [
    "check_arm",
    "check_callable",
    "check_flag",
    "count",
    "finite_array",
    "finite_number",
    "gain_matrix",
    "joint_vector",
    "per_joint",
    "link",
    "non_negative",
    "positive",
    "symmetric_matrix",
    "torque",
    "vector",
]

# Relative tolerance of the symmetry test: matrices assembled in floating point
# (e.g. Lambda = J^-T M J^-1) are symmetric only to rounding.
SYMMETRY_RTOL = 1e-8

_FLOAT = np.dtype(float)


def finite_number(name: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float; ``ValueError`` naming ``name`` otherwise (bools rejected)."""
    return _real(name, value, "a number", unit)


def positive(name: str, value: object, unit: str = "") -> float:
    """``value`` as a positive finite float; ``ValueError`` naming ``name`` otherwise."""
    x = _real(name, value, "a positive number", unit)
    if not x > 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return x


def non_negative(name: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float ``>= 0``; ``ValueError`` naming ``name`` otherwise."""
    x = finite_number(name, value, unit)
    if x < 0.0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return x


def count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` as an integer ``>= minimum`` (bools and floats rejected)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    try:
        n = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}") from None
    if n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n}")
    return n


def link(name: str, value: object) -> int:
    """A link index ``0, 1`` or ``2`` (0 is the link next to the base); bools rejected."""
    if isinstance(value, bool) or value not in (0, 1, 2):
        raise ValueError(f"{name} must be 0, 1 or 2 (0 is the link next to the base), "
                         f"got {value!r}")
    return int(value)  # type: ignore[call-overload]


def check_flag(name: str, value: object) -> bool:
    """``value`` if it is ``True`` or ``False``; ``ValueError`` otherwise (no truthy guesses)."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return value


def check_callable(name: str, value: object, signature: str) -> Callable:
    """``value`` if it is callable; ``ValueError`` naming the expected ``signature`` otherwise."""
    if not callable(value):
        raise ValueError(f"{name} must be callable {signature}, got {value!r}")
    return value


def check_arm(value: object, name: str = "arm"):
    """``value`` if it is an arm model; ``ValueError`` otherwise.

    An arm model is a :class:`planar3dof.Arm` or anything built like one: an
    :class:`~planar3dof.ArmParams` in ``params`` and the model's evaluation
    methods. The check looks at that shape rather than at the class, so that this
    module (the bottom layer, which every model module uses) never imports the
    model built on top of it.
    """
    if not (isinstance(getattr(value, "params", None), ArmParams)
            and all(callable(getattr(value, m, None)) for m in _ARM_METHODS)):
        raise ValueError(f"{name} must be a planar3dof.Arm, got {type(value).__name__}")
    return value


# what check_arm requires of an arm model besides its ArmParams
_ARM_METHODS = ("forward_kinematics", "jacobian", "mass_matrix", "coriolis_matrix", "gravity",
                "single_state_dynamics")


def finite_array(name: str, value: object, last: int | None = None,
                 what: str = "real numbers") -> np.ndarray:
    """A finite float array (a copy), optionally with last axis of length ``last``."""
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        shape = "" if last is None else f" of shape ({last},) or (..., {last})"
        raise ValueError(f"{name} must be {what}{shape}, got {value!r}") from None
    if last is not None and (a.ndim == 0 or a.shape[-1] != last):
        raise ValueError(f"{name} must have shape ({last},) or (..., {last}), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def vector(name: str, value: object, size: int = 3, what: str = "real numbers") -> np.ndarray:
    """A finite float vector of shape ``(size,)`` (a copy); ``ValueError`` naming ``name``."""
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} {what}, got {value!r}") from None
    if a.shape != (size,):
        raise ValueError(f"{name} must be {size} {what} (shape ({size},)), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def joint_vector(name: str, value: object) -> np.ndarray:
    """One joint-space vector, shape ``(3,)``, finite (fast for ndarrays and tuples)."""
    v = checked(name, value)
    if not isinstance(v, tuple):
        raise ValueError(f"{name} must have shape (3,), got shape {np.shape(value)}")
    return np.array(v)


def per_joint(name: str, value: object, what: str) -> np.ndarray:
    """One positive number or three, as three values (a gain or a threshold per joint).

    ``what`` names the quantity with its unit for the message, e.g. ``"K_I in 1/s"``.
    """
    a = finite_array(name, value, what=what)
    if a.ndim == 0:
        a = np.full(3, float(a))
    if a.shape != (3,) or not (a > 0.0).all():
        raise ValueError(f"{name} must be {what}, one positive number or three, got "
                         f"{a.tolist()}")
    return a


def torque(name: str, value: object) -> np.ndarray:
    """Joint torques returned by a controller, block or disturbance: shape ``(3,)``, finite."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (3,):
        tau = value  # the common case, on the logging path: nothing to convert
    else:
        try:
            tau = as_float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} returned {value!r}, expected joint torques of shape (3,) "
                             "in N m") from None
        if tau.shape != (3,):
            raise ValueError(f"{name} returned shape {tau.shape}, expected joint torques of "
                             "shape (3,)")
    if not math.isfinite(sum(tau.tolist())):
        raise ValueError(f"{name} returned {tau.tolist()}: joint torques must be finite")
    return tau


def gain_matrix(name: str, value: object, size: int = 3, definite: str | None = None
                ) -> np.ndarray:
    """A gain given as a scalar, ``size`` diagonal values or a ``size x size`` matrix.

    Parameters
    ----------
    name : str
        Argument name for the error message.
    value : float, array_like (size,) or (size, size)
    size : int
        Dimension of the space the gain acts on.
    definite : {None, "positive", "semi"}
        ``None`` checks only shape and finiteness. ``"positive"`` also requires a
        symmetric positive definite matrix (a stiffness), ``"semi"`` a symmetric
        positive semidefinite one (a damping; zero allowed).

    Returns
    -------
    K : ndarray, shape (size, size)
    """
    try:
        K = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, {size} numbers or a {size}x{size} matrix, "
                         f"got {value!r}") from None
    if K.ndim == 0:
        K = K * np.eye(size)
    elif K.shape == (size,):
        K = np.diag(K)
    elif K.shape != (size, size):
        raise ValueError(f"{name} must be a number, {size} numbers or a {size}x{size} matrix, "
                         f"got shape {K.shape}")
    if not np.isfinite(K).all():
        raise ValueError(f"{name} must be finite, got {K.tolist()}")
    if definite is None:
        return K
    if definite not in ("positive", "semi"):
        raise ValueError(f"definite must be None, 'positive' or 'semi', got {definite!r}")
    K = symmetric_matrix(name, K, size)
    smallest = float(np.linalg.eigvalsh(K)[0])
    level = size * np.finfo(float).eps * max(float(np.abs(K).max()), 1e-300)
    if definite == "positive" and smallest <= level:
        raise ValueError(f"{name} must be positive definite, but its smallest eigenvalue is "
                         f"{smallest:.3g}")
    if definite == "semi" and smallest < -level:
        raise ValueError(f"{name} must be positive semidefinite, but its smallest eigenvalue "
                         f"is {smallest:.3g}")
    return K


def symmetric_matrix(name: str, value: object, size: int | None = None) -> np.ndarray:
    """A finite, square, symmetric float matrix (symmetrised to rounding).

    Raises ``ValueError`` naming ``name`` for another shape, a non-finite entry or
    an asymmetry beyond rounding (relative tolerance ``SYMMETRY_RTOL``).
    """
    expected = "a square matrix" if size is None else f"a {size}x{size} matrix"
    try:
        A = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {expected} of real numbers, got {value!r}") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0 or (
            size is not None and A.shape[0] != size):
        raise ValueError(f"{name} must be {expected}, got shape {A.shape}")
    scale = float(np.abs(A).max())  # NaN or inf if any entry is
    if not math.isfinite(scale):
        raise ValueError(f"{name} must be finite, got {A.tolist()}")
    difference = A - A.T
    asymmetry = float(np.abs(difference).max())
    if asymmetry > SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} must be symmetric, but |{name} - {name}^T| reaches "
                         f"{asymmetry:.3g}")
    return A if asymmetry == 0.0 else A - 0.5 * difference


def _real(name: str, value: object, what: str, unit: str) -> float:
    """``value`` as a finite float, or a ``ValueError`` saying it must be ``what``."""
    what = f"{what} in {unit}" if unit else what
    if isinstance(value, bool):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x
