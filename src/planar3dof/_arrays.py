"""Input checking and output assembly shared by the model's methods.

Every model method accepts one configuration (shape ``(3,)``) or a batch
(shape ``(..., 3)``). A single state is carried as a tuple of Python floats,
so that the closed-form formulas run on plain floats without NumPy overhead;
a batch is carried as an ndarray and the same formulas broadcast over it.
"""

from __future__ import annotations

import math

import numpy as np

Single = tuple[float, float, float]
State = Single | np.ndarray

_isfinite = math.isfinite
_FLOAT = np.dtype(float)

__all__ = ["as_float", "checked", "combine", "split", "vector", "matrix", "batch_shape"]


def as_float(value: object, copy: bool = False) -> np.ndarray:
    """``value`` as a float ndarray; ``TypeError`` or ``ValueError`` if it is not real numbers.

    Unlike ``np.asarray(value, dtype=float)``, complex numbers are refused instead of
    losing their imaginary part with a warning.
    """
    a = np.array(value, copy=True) if copy else np.asarray(value)
    if a.dtype.kind == "c":
        raise TypeError("complex numbers are not real numbers")
    return a.astype(float, copy=False)


def checked(name: str, value: object) -> State:
    """Validate a joint-space vector or a batch of them.

    Returns a tuple of three floats for shape ``(3,)`` and a float ndarray of
    shape ``(..., 3)`` otherwise. Raises ``ValueError`` naming ``name`` for a
    wrong shape, a non-numeric value, NaN or inf.
    """
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (3,):
        v = value.tolist()
        if not (_isfinite(v[0]) and _isfinite(v[1]) and _isfinite(v[2])):
            raise ValueError(f"{name} must be finite, got {v}")
        return (v[0], v[1], v[2])
    if type(value) in (tuple, list) and len(value) == 3:  # type: ignore[arg-type]
        try:
            single = (float(value[0]), float(value[1]), float(value[2]))  # type: ignore[index]
        except (TypeError, ValueError):
            single = None
        if single is not None:
            if not (_isfinite(single[0]) and _isfinite(single[1])
                    and _isfinite(single[2])):
                raise ValueError(f"{name} must be finite, got {single}")
            return single
    try:
        a = as_float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be real numbers of shape (3,) or (..., 3), got {value!r}"
        ) from None
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (..., 3), got shape {a.shape}")
    if a.ndim == 1:
        v = a.tolist()
        if not (_isfinite(v[0]) and _isfinite(v[1]) and _isfinite(v[2])):
            raise ValueError(f"{name} must be finite, got {v}")
        return (v[0], v[1], v[2])
    if not np.isfinite(a).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"{name} must be finite; found NaN or inf at index {bad}")
    return a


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
