"""Angle helpers: the one place where angles are wrapped."""

from __future__ import annotations

import numpy as np

from .validation import finite_array

__all__ = ["wrap_angle"]


def wrap_angle(angle):
    r"""Wrap angles to the interval (-pi, pi].

    .. math:: \operatorname{wrap}(a) = \pi - \big((\pi - a) \bmod 2\pi\big)

    Parameters
    ----------
    angle : float or array_like
        Angles in rad, any shape; real and finite.

    Returns
    -------
    wrapped : float or ndarray
        Same shape; ``wrapped - angle`` is a multiple of 2 pi.

    Raises
    ------
    ValueError
        Naming ``angle``, for a value that is not real numbers (None, text,
        complex), NaN or inf, or beyond
        :data:`~planar3dof.validation.MAGNITUDE_LIMIT`: there is no angle to wrap.
    """
    return _wrap(finite_array("angle", angle, what="angles in rad"))


def _wrap(a: np.ndarray):
    """:func:`wrap_angle` of a checked float array (the library's inner loops)."""
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return float(wrapped) if wrapped.ndim == 0 else wrapped
