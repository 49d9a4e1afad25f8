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

What counts as a real number here: an ``int``, a ``float`` or a NumPy array of
them (bools as numbers are refused); strings and complex values are refused
instead of being parsed or losing their imaginary part, and so is every value
beyond :data:`MAGNITUDE_LIMIT` in magnitude. :func:`positive` also refuses a
value below ``1 / MAGNITUDE_LIMIT``, so that dividing by a checked duration or
rate cannot overflow either.

The model's hot path (:mod:`planar3dof._arrays`) keeps its own float-tuple
check for speed; :func:`joint_vector` builds on it.
"""

from __future__ import annotations

import math
import operator
import reprlib
from collections.abc import Callable, Mapping

import numpy as np

from ._arrays import MAGNITUDE_LIMIT, as_float, checked

__all__ = [
    "check_arm",
    "check_callable",
    "check_flag",
    "check_state",
    "constant_or_series",
    "count",
    "finite_array",
    "finite_number",
    "gain_matrix",
    "joint_vector",
    "label",
    "per_joint",
    "link",
    "non_negative",
    "position_or_pose",
    "positive",
    "series",
    "signal_of",
    "strings",
    "symmetric_matrix",
    "time_limit",
    "time_samples",
    "torque",
    "unit_interval",
    "vector",
    "MAGNITUDE_LIMIT",
]


# Relative tolerance of the symmetry test: matrices assembled in floating point
# (e.g. Lambda = J^-T M J^-1) are symmetric only to rounding.
SYMMETRY_RTOL = 1e-8

_FLOAT = np.dtype(float)


def finite_number(name: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float; ``ValueError`` naming ``name`` otherwise (bools rejected)."""
    return _real(name, value, "a number", unit)


def positive(name: str, value: object, unit: str = "") -> float:
    """``value`` as a positive finite float; ``ValueError`` naming ``name`` otherwise.

    The value must lie in ``[1 / MAGNITUDE_LIMIT, MAGNITUDE_LIMIT]`` (1e-100 to
    1e100), so that its inverse and its square are finite too: a duration, a
    rate or a tolerance that something divides by.
    """
    x = _real(name, value, "a positive number", unit)
    if not x > 0.0:
        raise ValueError(f"{name} must be positive and finite, got {_shown(value)}")
    if x < 1.0 / MAGNITUDE_LIMIT:
        raise ValueError(f"{name} must be at least {1.0 / MAGNITUDE_LIMIT:g}"
                         f"{' ' + unit if unit else ''} (dividing by a smaller value overflows), "
                         f"got {x:g}")
    return x


def non_negative(name: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float ``>= 0``; ``ValueError`` naming ``name`` otherwise."""
    x = finite_number(name, value, unit)
    if x < 0.0:
        raise ValueError(f"{name} must be non-negative, got {_shown(value)}")
    return x


def count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` as an integer ``>= minimum`` and at most MAGNITUDE_LIMIT (bools and floats
    rejected)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {_shown(value)}")
    try:
        n = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {_shown(value)}") from None
    if n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n}")
    if n > MAGNITUDE_LIMIT:
        raise ValueError(f"{name} must be at most {MAGNITUDE_LIMIT:g}, got {_shown(value)}")
    return n


def link(name: str, value: object) -> int:
    """A link index ``0, 1`` or ``2`` (0 is the link next to the base); bools rejected."""
    if isinstance(value, bool) or value not in (0, 1, 2):
        raise ValueError(f"{name} must be 0, 1 or 2 (0 is the link next to the base), "
                         f"got {_shown(value)}")
    return int(value)  # type: ignore[call-overload]


def time_limit(name: str, value: object, unit: str = "s") -> float:
    """``value`` as a float that may also be ``inf`` or ``-inf`` (no limit): a time bound.

    Finite values as for :func:`finite_number`; NaN, bools, text and complex
    values refused with a ``ValueError`` naming ``name``.
    """
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
            value, (bool, np.bool_)) and math.isinf(value):
        return float(value)
    try:
        return _real(name, value, "a number", unit)
    except ValueError as error:
        raise ValueError(f"{error} (or inf for no limit)") from None


def label(name: str, value: object) -> str:
    """``value`` if it is a non-empty string (a block's name, an argument's name for a message)."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must be a non-empty string, got {_shown(value)}")
    return value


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
    :class:`~planar3dof.ArmParams` in ``params`` (anything with its fields and its
    lumped ``constants``) and the model's evaluation methods. The check looks at
    that shape rather than at the class, so that this module (the bottom layer,
    which every model module and :class:`~planar3dof.ArmParams` itself use) never
    imports the modules built on top of it.
    """
    params = getattr(value, "params", None)
    kinds = (type(value), type(params))
    if kinds in _ARM_KINDS:  # a class of arm (and of parameters) that passed before
        return value
    if not (all(hasattr(params, f) for f in _PARAMS_FIELDS)
            and all(callable(getattr(value, m, None)) for m in _ARM_METHODS)):
        raise ValueError(f"{name} must be a planar3dof.Arm, got {type(value).__name__}")
    if len(_ARM_KINDS) < 64:
        _ARM_KINDS.add(kinds)
    return value


def check_state(value: object, name: str = "state"):
    """``value`` if it is a :class:`planar3dof.RobotState` (or built like one); ``ValueError``.

    As :func:`check_arm`, the check looks at the shape (an arm model in ``arm``,
    the joint state and its derived quantities) rather than at the class.
    """
    # the derived quantities are looked up on the class: on the instance they would be computed
    if not (all(hasattr(value, a) for a in _STATE_INPUTS)
            and all(hasattr(type(value), a) for a in _STATE_QUANTITIES)
            and hasattr(getattr(value, "arm", None), "params")):
        raise ValueError(f"{name} must be a planar3dof.RobotState, got {type(value).__name__}")
    return value


def signal_of(result: object, name: object) -> np.ndarray:
    """The logged output of the block ``name`` in a simulation ``result``, one row per sample.

    Raises ``ValueError`` naming ``result`` if it is not a
    :class:`~planar3dof.SimulationResult` (anything with sample times ``t`` and
    a mapping ``signals``), and naming ``name`` if the run has no such block.
    """
    signals = getattr(result, "signals", None)
    if not (isinstance(signals, Mapping) and hasattr(result, "t")):
        raise ValueError(f"result must be a planar3dof.SimulationResult, got "
                         f"{type(result).__name__}")
    label("name", name)
    if name not in signals:
        raise ValueError(f"name must be the name of a block of the run, but the result has no "
                         f"block {name!r}; its blocks are {sorted(signals)}")
    return np.asarray(signals[name], dtype=float)


_STATE_INPUTS = ("arm", "q", "dq", "t", "signals")
_STATE_QUANTITIES = ("x", "dx", "J", "dJ", "M")

# the (arm class, parameter class) pairs check_arm has passed: their methods and fields are
# those of the classes (an Arm's params are set in its constructor, an ArmParams' fields in its)
_ARM_KINDS: set[tuple[type, type]] = set()

# what check_arm requires of an arm model: the fields of its ArmParams and its methods
_PARAMS_FIELDS = ("l", "lc", "m", "I", "g0", "e_g", "friction", "constants")
_ARM_METHODS = ("forward_kinematics", "jacobian", "mass_matrix", "coriolis_matrix", "gravity",
                "single_state_dynamics")


def finite_array(name: str, value: object, last: int | None = None,
                 what: str = "real numbers") -> np.ndarray:
    """A finite float array (a copy), optionally with last axis of length ``last``."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.ndim == 1 and (
            last is None or value.shape[0] == last):
        a = value.copy()  # the common case, one vector: no conversion
        _check_range(name, a)
        return a
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        shape = "" if last is None else f" of shape ({last},) or (..., {last})"
        raise ValueError(f"{name} must be {what}{shape}, got {_shown(value)}") from None
    if last is not None and (a.ndim == 0 or a.shape[-1] != last):
        raise ValueError(f"{name} must have shape ({last},) or (..., {last}), got shape {a.shape}")
    _check_range(name, a)
    return a


def vector(name: str, value: object, size: int = 3, what: str = "real numbers") -> np.ndarray:
    """A finite float vector of shape ``(size,)`` (a copy); ``ValueError`` naming ``name``."""
    try:
        a = as_float(value, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} {what}, got {_shown(value)}") from None
    if a.shape != (size,):
        raise ValueError(f"{name} must be {size} {what} (shape ({size},)), got shape {a.shape}")
    _check_range(name, a)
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
    if a.shape != (3,) or not (a >= 1.0 / MAGNITUDE_LIMIT).all():
        raise ValueError(f"{name} must be {what}, one positive number or three (each at least "
                         f"{1.0 / MAGNITUDE_LIMIT:g}), got {_shown(a)}")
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


def gain_matrix(name: str, value: object, size: int = 3, definite: str | None = None, *,
                like: str | None = None) -> np.ndarray:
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
        positive semidefinite one (a damping; zero allowed); a message then
        gives the smallest eigenvalue.
    like : str, optional
        The argument whose size ``size`` is, named in the message for another size.

    Returns
    -------
    K : ndarray, shape (size, size)
    """
    label("name", name)
    size = count("size", size)
    if definite not in (None, "positive", "semi"):
        raise ValueError(f"definite must be None, 'positive' or 'semi', got {_shown(definite)}")
    expected = f"a number, {size} numbers or a {size}x{size} matrix"
    if like is not None:
        expected += f" (the size of {like})"
    try:
        K = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {expected}, got {_shown(value)}") from None
    if K.ndim == 0 or K.shape == (size,) or K.shape == (size, size):
        _check_range(name, K)
    else:
        raise ValueError(f"{name} must be {expected}, got shape {K.shape}")
    diagonal = K.ndim < 2  # given as a number or the diagonal: its eigenvalues are those values
    if definite is not None and diagonal:
        values = K.ravel().tolist()
        smallest, largest = min(values), max(abs(v) for v in values)
    if K.ndim == 0:
        K = K * np.eye(size)
    elif K.ndim == 1:
        K = np.diag(K)
    if definite is None:
        return K
    if not diagonal:
        K = symmetric_matrix(name, K, size)
        smallest, largest = float(np.linalg.eigvalsh(K)[0]), float(np.abs(K).max())
    level = size * np.finfo(float).eps * max(largest, 1e-300)
    if definite == "positive" and smallest <= level:
        raise ValueError(f"{name} must be positive definite, but its smallest eigenvalue is "
                         f"{smallest:.3g}")
    if definite == "semi" and smallest < -level:
        raise ValueError(f"{name} must be positive semidefinite, but its smallest eigenvalue "
                         f"is {smallest:.3g}")
    return K


def symmetric_matrix(name: str, value: object, size: int | None = None, *,
                     like: str | None = None) -> np.ndarray:
    """A finite, square, symmetric float matrix (symmetrised to rounding).

    Raises ``ValueError`` naming ``name`` for another shape (``size`` if given: the
    size of the argument ``like``, if given, which the message names too), a
    non-finite entry or an asymmetry beyond rounding (relative tolerance
    ``SYMMETRY_RTOL``).
    """
    expected = "a square matrix" if size is None else f"a {size}x{size} matrix"
    if like is not None:
        expected += f" (the size of {like})"
    try:
        A = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {expected} of real numbers, "
                         f"got {_shown(value)}") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0 or (
            size is not None and A.shape[0] != size):
        raise ValueError(f"{name} must be {expected}, got shape {A.shape}")
    _check_range(name, A)
    if A.shape[0] <= 3:  # an inertia or a gain, at every controller call: on floats
        rows = A.tolist()
        scale = max(abs(x) for row in rows for x in row)
        asymmetry = max((abs(rows[i][j] - rows[j][i]) for i in range(len(rows))
                         for j in range(i)), default=0.0)
        if asymmetry == 0.0:
            return A
    else:
        scale, asymmetry = float(np.abs(A).max()), float(np.abs(A - A.T).max())
    if asymmetry > SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} must be symmetric, but |{name} - {name}^T| reaches "
                         f"{asymmetry:.3g}")
    return A if asymmetry == 0.0 else A - 0.5 * (A - A.T)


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
    _check_range(name, a)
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
    """``ValueError`` naming the index of the first NaN or inf of ``a``, if there is one
    (or of the first entry beyond :data:`MAGNITUDE_LIMIT`)."""
    _check_range(name, a, hint)


def _check_range(name: str, a: np.ndarray, hint: str | None = None) -> None:
    """``ValueError`` naming ``name`` unless every entry is finite and within MAGNITUDE_LIMIT.

    ``hint=None`` shows the value in the message (a short argument), a string
    names the index of the first bad entry and appends the hint (a logged series).
    """
    if a.size <= 16:  # a few entries (a vector, a gain): plain floats cost less than ufuncs
        v = a.ravel().tolist()
        # a finite sum rules out NaN and inf, and then min and max compare every entry
        if not v or (math.isfinite(sum(v)) and -MAGNITUDE_LIMIT <= min(v)
                     and max(v) <= MAGNITUDE_LIMIT):
            return
    elif (np.abs(a) <= MAGNITUDE_LIMIT).all():  # False for NaN as well
        return
    inside = np.abs(a) <= MAGNITUDE_LIMIT
    finite = np.isfinite(a)
    if not finite.all():
        if hint is None:
            raise ValueError(f"{name} must be finite, got {_shown(a)}")
        bad = tuple(int(i) for i in np.argwhere(~finite)[0])
        raise ValueError(f"{name} must be finite; found NaN or inf at index {bad}{hint}")
    bad = tuple(int(i) for i in np.argwhere(~inside)[0])
    where = f" at index {bad}" if bad else ""
    raise ValueError(f"{name} must be at most {MAGNITUDE_LIMIT:g} in magnitude (beyond any "
                     f"physical value in SI units), got {float(a[bad]):g}{where}")


def _real(name: str, value: object, what: str, unit: str) -> float:
    """``value`` as a finite float, or a ``ValueError`` saying it must be ``what``."""
    what = f"{what} in {unit}" if unit else what
    # no bools, no text to parse, no complex numbers (float() would drop the imaginary part)
    kind = getattr(getattr(value, "dtype", None), "kind", "f")
    if isinstance(value, (bool, str, bytes, complex)) or kind not in "iuf":
        raise ValueError(f"{name} must be {what}, got {_shown(value)}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be {what}, got {_shown(value)}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {_shown(value)}")
    if abs(x) > MAGNITUDE_LIMIT:
        raise ValueError(f"{name} must be at most {MAGNITUDE_LIMIT:g} in magnitude (beyond any "
                         f"physical value in SI units), got {x:g}")
    return x
