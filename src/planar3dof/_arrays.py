"""Input checking and output assembly shared by the model's methods.

Every model method accepts one configuration (shape ``(3,)``) or a batch
(shape ``(..., 3)``). A single state is carried as a tuple of Python floats,
so that the closed-form formulas run on plain floats without NumPy overhead;
a batch is carried as an ndarray and the same formulas broadcast over it.
"""

from __future__ import annotations

import math
import reprlib

import numpy as np

Single = tuple[float, float, float]
State = Single | np.ndarray

#: Largest magnitude of any real number the library accepts as input. Physical
#: quantities in SI units lie far inside it, and a product of up to three such
#: numbers (or of one and the square of the inverse of a positive one, which must
#: be at least ``1 / MAGNITUDE_LIMIT``) stays finite in double precision (below
#: 1.8e308): a formula evaluated on checked inputs does not overflow to inf or NaN,
#: or raise ``OverflowError``. Checked here for the model's inputs and in
#: :mod:`planar3dof.validation` for everything else.
MAGNITUDE_LIMIT = 1e100

_LIMIT = MAGNITUDE_LIMIT
_isfinite = math.isfinite
_FLOAT = np.dtype(float)
_REAL_KINDS = "biufO"  # bool, integer, float and object arrays (objects checked by astype)
_SCALARS = (float, int)  # exact types: bool, str, complex and NumPy scalars take the long way

__all__ = ["MAGNITUDE_LIMIT", "as_float", "checked", "combine", "split", "vector", "matrix",
           "batch_shape", "dot3", "cross3"]


def as_float(value: object, copy: bool = False) -> np.ndarray:
    """``value`` as a float ndarray; ``TypeError`` or ``ValueError`` if it is not real numbers.

    Unlike ``np.asarray(value, dtype=float)``, complex numbers are refused instead of
    losing their imaginary part with a warning, and strings instead of being parsed
    (only bools, integers, floats and objects that convert to float pass).
    """
    a = np.array(value, copy=True) if copy else np.asarray(value)
    if a.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"{a.dtype} values are not real numbers")
    try:
        return a.astype(float, copy=False)
    except OverflowError:  # a Python int beyond the float range, in an object array
        raise ValueError("an integer beyond the range of floats") from None


def checked(name: str, value: object) -> State:
    """Validate a joint-space vector or a batch of them.

    Returns a tuple of three floats for shape ``(3,)`` and a float ndarray of
    shape ``(..., 3)`` otherwise. Raises ``ValueError`` naming ``name`` for a
    wrong shape, a non-numeric value, NaN, inf or a value beyond :data:`MAGNITUDE_LIMIT`
    (one comparison per entry, as cheap as a test for NaN and inf).
    """
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (3,):
        v = value.tolist()
        if not (-_LIMIT <= v[0] <= _LIMIT and -_LIMIT <= v[1] <= _LIMIT
                and -_LIMIT <= v[2] <= _LIMIT):
            raise ValueError(_out_of_range(name, v))
        return (v[0], v[1], v[2])
    if type(value) in (tuple, list) and len(value) == 3:  # type: ignore[arg-type]
        a0, a1, a2 = value  # type: ignore[misc]
        if type(a0) in _SCALARS and type(a1) in _SCALARS and type(a2) in _SCALARS:
            try:
                single = (float(a0), float(a1), float(a2))
            except OverflowError:  # an int beyond the float range
                raise ValueError(f"{name} must be finite, got {_short(value)}") from None
            if not (-_LIMIT <= single[0] <= _LIMIT and -_LIMIT <= single[1] <= _LIMIT
                    and -_LIMIT <= single[2] <= _LIMIT):
                raise ValueError(_out_of_range(name, single))
            return single
    try:
        a = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be real numbers of shape (3,) or (..., 3), got {_short(value)}"
        ) from None
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (..., 3), got shape {a.shape}")
    if a.ndim == 1:
        v = a.tolist()
        if not (-_LIMIT <= v[0] <= _LIMIT and -_LIMIT <= v[1] <= _LIMIT
                and -_LIMIT <= v[2] <= _LIMIT):
            raise ValueError(_out_of_range(name, v))
        return (v[0], v[1], v[2])
    inside = np.abs(a) <= _LIMIT  # False for NaN too
    if not inside.all():
        bad = tuple(int(i) for i in np.argwhere(~inside)[0])
        if not np.isfinite(a[bad]):
            raise ValueError(f"{name} must be finite; found NaN or inf at index {bad}")
        raise ValueError(f"{name} must be at most {_LIMIT:g} in magnitude, got {a[bad]:g} at "
                         f"index {bad}")
    return a


def _out_of_range(name: str, values) -> str:
    """The message for three values of which one is NaN, inf or beyond MAGNITUDE_LIMIT."""
    if all(_isfinite(v) for v in values):
        return f"{name} must be at most {_LIMIT:g} in magnitude, got {list(values)}"
    return f"{name} must be finite, got {list(values)}"


def _short(value: object) -> str:
    """A shortened ``repr`` for a message (long lists and strings elided)."""
    return reprlib.repr(value)


def batch_shape(*values: State) -> tuple[int, ...] | None:
    """Broadcast batch shape of checked values, or ``None`` if all are single."""
    shapes = [v.shape[:-1] for v in values if isinstance(v, np.ndarray)]
    if not shapes:
        return None
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        raise ValueError(
            "batch shapes of the arguments do not broadcast: "
            + ", ".join(str(s + (3,)) for s in shapes)
        ) from None


def combine(*values: State) -> tuple[list[State], tuple[int, ...] | None]:
    """Bring checked values to a common form: all single, or all ndarrays."""
    shape = batch_shape(*values)
    if shape is None:
        return list(values), None
    return [np.asarray(v, dtype=float) for v in values], shape


def split(v: State):
    """The three components of a single state or a batch."""
    if isinstance(v, tuple):
        return v
    return v[..., 0], v[..., 1], v[..., 2]


def vector(entries, shape: tuple[int, ...] | None) -> np.ndarray:
    """Stack three entries (floats or arrays) into shape ``(3,)`` or ``shape + (3,)``."""
    if shape is None:
        return np.array(entries, dtype=float)
    out = np.empty(shape + (len(entries),))
    for i, e in enumerate(entries):
        out[..., i] = e
    return out


def matrix(rows, shape: tuple[int, ...] | None) -> np.ndarray:
    """Stack nested rows of entries into shape ``(r, c)`` or ``shape + (r, c)``."""
    if shape is None:
        return np.array(rows, dtype=float)
    out = np.empty(shape + (len(rows), len(rows[0])))
    for i, row in enumerate(rows):
        for j, e in enumerate(row):
            out[..., i, j] = e
    return out


def dot3(a, b):
    """Dot product of two 3-vectors given by their entries (floats or arrays)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a, b):
    """Cross product ``a x b`` of two 3-vectors given by their entries, as a tuple."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
