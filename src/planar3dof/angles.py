"""Angle helpers: the one place where angles are wrapped."""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(angle):
    """Wrap angles to the interval (-pi, pi].

    Parameters
    ----------
    angle : float or array_like
        Angles in rad, any shape.

    Returns
    -------
    wrapped : float or ndarray
        Same shape; ``wrapped - angle`` is a multiple of 2 pi.
    """
    a = np.asarray(angle, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return float(wrapped) if wrapped.ndim == 0 else wrapped
