"""Input checks shared by the whole library: one place, one wording.

Every public function checks its arguments with these helpers and raises a
``ValueError`` that names the argument and says what was expected, instead of
letting a wrong shape, NaN or inf travel into NumPy. Each helper returns the
value in the form the caller computes with (a float, an int, an ndarray).

Logged signals have their own helpers: :func:`time_samples` for the sample
times, :func:`series` for values with one row per sample and
:func:`constant_or_series` for a value that may also be constant. Their
messages give the index of the first NaN or inf, which is where a failed
simulation went wrong.

The model's hot path (:mod:`planar3dof._arrays`) keeps its own float-tuple
check for speed; :func:`joint_vector` builds on it.
"""

from __future__ import annotations

import math
import operator
import reprlib
from collections.abc import Callable

import numpy as np

from ._arrays import as_float, checked
from .params import ArmParams

__all__ = [
    "check_arm",
    "check_callable",
    "check_flag",
    "constant_or_series",
    "count",
    "finite_array",
    "finite_number",
    "gain_matrix",
    "joint_vector",
    "per_joint",
    "link",
    "non_negative",
    "position_or_pose",
    "positive",
    "series",
    "strings",
    "symmetric_matrix",
    "time_samples",
    "torque",
    "unit_interval",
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
        raise ValueError(f"{name} must be positive and finite, got {_shown(value)}")
    return x


def non_negative(name: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float ``>= 0``; ``ValueError`` naming ``name`` otherwise."""
    x = finite_number(name, value, unit)
    if x < 0.0:
        raise ValueError(f"{name} must be non-negative, got {_shown(value)}")
    return x


def count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` as an integer ``>= minimum`` (bools and floats rejected)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {_shown(value)}")
    try:
        n = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {_shown(value)}") from None
    if n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n}")
    return n


def link(name: str, value: object) -> int:
    """A link index ``0, 1`` or ``2`` (0 is the link next to the base); bools rejected."""
    if isinstance(value, bool) or value not in (0, 1, 2):
        raise ValueError(f"{name} must be 0, 1 or 2 (0 is the link next to the base), "
                         f"got {_shown(value)}")
    return int(value)  # type: ignore[call-overload]


def check_flag(name: str, value: object) -> bool:
    """``value`` if it is ``True`` or ``False``; ``ValueError`` otherwise (no truthy guesses)."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be True or False, got {_shown(value)}")
    return value


def check_callable(name: str, value: object, signature: str) -> Callable:
    """``value`` if it is callable; ``ValueError`` naming the expected ``signature`` otherwise."""
    if not callable(value):
        raise ValueError(f"{name} must be callable {signature}, got {_shown(value)}")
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
        raise ValueError(f"{name} must be {what}{shape}, got {_shown(value)}") from None
    if last is not None and (a.ndim == 0 or a.shape[-1] != last):
        raise ValueError(f"{name} must have shape ({last},) or (..., {last}), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {_shown(a)}")
    return a


def vector(name: str, value: object, size: int = 3, what: str = "real numbers") -> np.ndarray:
    """A finite float vector of shape ``(size,)`` (a copy); ``ValueError`` naming ``name``."""
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} {what}, got {_shown(value)}") from None
    if a.shape != (size,):
        raise ValueError(f"{name} must be {size} {what} (shape ({size},)), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {_shown(a)}")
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
                         f"{_shown(a)}")
    return a


def torque(name: str, value: object) -> np.ndarray:
    """Joint torques returned by a controller, block or disturbance: shape ``(3,)``, finite."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (3,):
        tau = value  # the common case, on the logging path: nothing to convert
    else:
        try:
            tau = as_float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} returned {_shown(value)}, expected joint torques of "
                             "shape (3,) in N m") from None
        if tau.shape != (3,):
            raise ValueError(f"{name} returned shape {tau.shape}, expected joint torques of "
                             "shape (3,)")
    if not math.isfinite(sum(tau.tolist())):
        raise ValueError(f"{name} returned {_shown(tau)}: joint torques must be finite")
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
                         f"got {_shown(value)}") from None
    if K.ndim == 0:
        K = K * np.eye(size)
    elif K.shape == (size,):
        K = np.diag(K)
    elif K.shape != (size, size):
        raise ValueError(f"{name} must be a number, {size} numbers or a {size}x{size} matrix, "
                         f"got shape {K.shape}")
    if not np.isfinite(K).all():
        raise ValueError(f"{name} must be finite, got {_shown(K)}")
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
        raise ValueError(f"{name} must be {expected} of real numbers, "
                         f"got {_shown(value)}") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0 or (
            size is not None and A.shape[0] != size):
        raise ValueError(f"{name} must be {expected}, got shape {A.shape}")
    scale = float(np.abs(A).max())  # NaN or inf if any entry is
    if not math.isfinite(scale):
        raise ValueError(f"{name} must be finite, got {_shown(A)}")
    difference = A - A.T
    asymmetry = float(np.abs(difference).max())
    if asymmetry > SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} must be symmetric, but |{name} - {name}^T| reaches "
                         f"{asymmetry:.3g}")
    return A if asymmetry == 0.0 else A - 0.5 * difference


def unit_interval(name: str, value: object) -> float:
    """``value`` as a float in [0, 1] (an opacity, a fraction); bools rejected."""
    x = _real(name, value, "a number in [0, 1]", "")
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {x}")
    return x


def strings(name: str, value: object, size: int) -> list[str]:
    """``size`` entries as a list of str (legend labels, one per column); a bare str refused.

    Each entry is converted with ``str``, so numbers are allowed; a single string
    is refused instead of being split into its characters.
    """
    if isinstance(value, str):
        raise ValueError(f"{name} must be a sequence of {size} strings, not one string, "
                         f"got {_shown(value)}")
    try:
        out = [str(s) for s in value]  # type: ignore[attr-defined]
    except TypeError:
        raise ValueError(f"{name} must be a sequence of {size} strings, "
                         f"got {_shown(value)}") from None
    if len(out) != size:
        raise ValueError(f"{name} must have {size} entries (one per column), got {len(out)}: "
                         f"{_shown(out)}")
    return out


def position_or_pose(name: str, value: object) -> np.ndarray:
    """A TCP position ``[x, y]`` in m, shape ``(2,)``, or pose ``[x, y, phi]`` (rad), ``(3,)``.

    Returns a finite float copy; ``ValueError`` naming ``name`` for another
    shape, a non-numeric value, NaN or inf.
    """
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a position [x, y] in m or a pose [x, y, phi] "
                         f"(phi in rad), got {_shown(value)}") from None
    if a.shape not in ((2,), (3,)):
        raise ValueError(f"{name} must have shape (2,) for a position [x, y] in m or (3,) for a "
                         f"pose [x, y, phi] (phi in rad), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {_shown(a)}")
    return a


def time_samples(name: str, value: object, *, increasing: bool = False,
                 minimum: int = 1) -> np.ndarray:
    r"""Sample times in s: a finite 1-D float array (a copy) in time order.

    With ``increasing=False`` the times must be non-decreasing,
    :math:`t_{k+1} \ge t_k` (a log may repeat the time of a switch); with
    ``increasing=True`` strictly increasing, :math:`t_{k+1} > t_k` (needed to
    divide by the spacing).

    Parameters
    ----------
    name : str
        Argument name for the error message.
    value : array_like, shape (N,)
    increasing : bool, default False
        Refuse repeated times.
    minimum : int, default 1
        Smallest allowed number of samples ``N``.

    Returns
    -------
    t : ndarray, shape (N,)
    """
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers (times in s), "
                         f"got {_shown(value)}") from None
    if a.ndim != 1 or a.size < minimum:
        what = ("a non-empty 1-D array of times in s" if minimum <= 1
                else f"a 1-D array of at least {minimum} times in s")
        raise ValueError(f"{name} must be {what}, got shape {a.shape}")
    _finite_samples(name, a, "")
    step = np.diff(a)
    bad = np.flatnonzero(step <= 0.0 if increasing else step < 0.0)
    if bad.size:
        k = int(bad[0])
        order = "strictly increasing (no time repeated)" if increasing else \
            "non-decreasing (sample times in order)"
        raise ValueError(f"{name} must be {order}, but {name}[{k + 1}] = {float(a[k + 1])!r} "
                         f"follows {name}[{k}] = {float(a[k])!r}")
    return a


def series(name: str, value: object, width: int | tuple[int, ...] | None,
           n: int | None = None, *, times: str = "t") -> np.ndarray:
    """Samples over time, one row per sample: a finite float array (a copy) of shape ``(N, k)``.

    Parameters
    ----------
    name : str
        Argument name for the error message.
    value : array_like, shape (N, k), or (N,) for one column
        A 1-D value is one column (returned as ``(N, 1)``) when ``width`` is
        ``1`` or ``None``.
    width : int, tuple of int or None
        The allowed number(s) of columns ``k``; ``None`` allows any ``k >= 1``.
    n : int, optional
        The required number of samples ``N`` (the length of the sample times).
    times : str, default "t"
        Name of the sample times, for the message when ``N != n``.

    Returns
    -------
    values : ndarray, shape (N, k)
    """
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {_shown(value)}") from None
    widths = None if width is None else (width,) if isinstance(width, int) else tuple(width)
    if a.ndim == 1 and widths in (None, (1,)):
        a = a[:, None]
    if widths is None:
        expected, fits = "(N,) or (N, k)", a.ndim == 2 and a.shape[1] >= 1
    else:
        expected = "(N,)" if widths == (1,) else " or ".join(f"(N, {w})" for w in widths)
        fits = a.ndim == 2 and a.shape[1] in widths
    if not fits:
        raise ValueError(f"{name} must have shape {expected}, got shape {a.shape}")
    _finite_samples(name, a, " (keep only the samples before a failure)")
    if n is not None and len(a) != n:
        raise ValueError(f"{name} has {len(a)} samples but {times} has {n}: they must have "
                         "the same length N")
    return a


def constant_or_series(name: str, value: object, n: int, width: int) -> np.ndarray:
    """A constant of shape ``(k,)`` or one row per sample ``(n, k)``, returned as ``(n, k)``.

    For one column (``width == 1``) a scalar or shape ``(n,)`` is accepted too.
    Returns a finite float array of shape ``(n, width)`` (a copy).
    """
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {_shown(value)}") from None
    if width == 1 and a.ndim == 0:
        a = a.reshape(1)
    if width == 1 and a.ndim == 1 and a.size == n:
        a = a[:, None]
    if a.shape == (width,):
        a = np.repeat(a[None, :], n, axis=0)
    if a.shape != (n, width):
        raise ValueError(f"{name} must have shape ({width},) or ({n}, {width}) (a constant or "
                         f"one row per sample), got shape {a.shape}")
    _finite_samples(name, a, "")
    return a


def _shown(value: object, limit: int = 240) -> str:
    """``value`` for a message, short: an array rounded and elided (its shape and, if any,
    the index of its first NaN or inf named), other values by a shortened ``repr``."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf" and value.size <= 8:
        text = str(value.tolist())
    elif isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        text = " ".join(np.array2string(value, precision=4, threshold=8, edgeitems=2,
                                        separator=", ").split())
        if value.size > 8:
            text += f" (shape {value.shape})"
        if value.dtype.kind == "f" and value.size > 8 and not np.isfinite(value).all():
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(value))[0])
            text += f", NaN or inf first at index {bad}"
    else:
        text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = 6
_REPR.maxstring, _REPR.maxother, _REPR.maxlevel = 60, 60, 3


def _finite_samples(name: str, a: np.ndarray, hint: str) -> None:
    """``ValueError`` naming the index of the first NaN or inf of ``a``, if there is one."""
    if not np.isfinite(a).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"{name} must be finite; found NaN or inf at index {bad}{hint}")


def _real(name: str, value: object, what: str, unit: str) -> float:
    """``value`` as a finite float, or a ``ValueError`` saying it must be ``what``."""
    what = f"{what} in {unit}" if unit else what
    if isinstance(value, bool):
        raise ValueError(f"{name} must be {what}, got {_shown(value)}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {_shown(value)}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {_shown(value)}")
    return x
