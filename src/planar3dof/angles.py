"""Angle helpers: the one place where angles are wrapped."""

from __future__ import annotations

import numpy as np

from .validation import finite_array

__all__ = ["wrap_angle"]

_PI, _TWO_PI = np.pi, 2.0 * np.pi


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
    """:func:`wrap_angle` of a checked float array (the library's inner loops).

    Up to three angles (one configuration) are wrapped on floats: Python's ``%``
    takes the sign of the divisor as ``np.mod`` does, with the same steps, so the
    results are the same floats.
    """
    if a.size <= 3:
        wrapped = [_PI - (_PI - v) % _TWO_PI for v in a.ravel().tolist()]
        return wrapped[0] if a.ndim == 0 else np.array(wrapped).reshape(a.shape)
    return _PI - np.mod(_PI - a, _TWO_PI)
