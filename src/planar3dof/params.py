"""Physical parameters of the 3-DOF planar arm (lab section 2.1, appendix A)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

from .validation import non_negative, vector

__all__ = ["ArmParams"]

Triple = tuple[float, float, float]


class _Constants(NamedTuple):
    """Lumped constants of the closed-form model, derived once per parameter set."""

    zeta: tuple[float, ...]  # zeta[0] is the lab's zeta_1, ..., zeta[8] is zeta_9
    gravity: Triple  # first moments of mass seen by joints 1, 2 and 3 along their links
    weights: tuple[Triple, Triple]  # gravity * g0 e_g[1] and gravity * g0 e_g[0], in N m


@dataclass(frozen=True)
class ArmParams:
    """Validated, immutable parameters of the arm, all in SI units.

    Link ``i`` (``i = 0, 1, 2`` here, 1, 2, 3 in the lab) turns about joint ``i``.
    Every triple is stored as a tuple of floats.

    Parameters
    ----------
    l : 3 floats, default ``(0.5, 0.5, 0.5)``
        Link lengths in m. With the defaults the stretched arm reaches exactly
        1.5 m, which the targets of Tasks 11 and 13 assume.
    lc : 3 floats, default ``l / 2``
        Distance in m from joint ``i`` to the centre of mass of link ``i``,
        measured along the link. Zero is allowed (mass centred on the axis).
    m : 3 floats, default ``(3.0, 2.0, 1.0)``
        Link masses in kg.
    I : 3 floats, default ``m * l**2 / 3``
        Moment of inertia of link ``i`` in kg m^2 about **its own joint axis**
        (as in appendix A), so it already contains ``m_i lc_i^2``. The default
        is a uniform rod turning about one end. ``I[i] >= m[i] * lc[i]**2`` is
        required (parallel-axis theorem).
    g0 : float, default 9.81
        Magnitude of gravity in m/s^2 (zero switches gravity off).
    e_g : 3 floats, default ``(0.0, 1.0, 0.0)``
        Unit vector pointing *against* gravity, in the base frame. The default
        puts gravity along -y, in the plane of motion. A component along z
        (normal to the plane) produces no joint torque.
    friction : 3 floats, default ``(0.1, 0.1, 0.1)``
        Viscous joint friction coefficients K_f in N m s/rad (Task 1 hint):
        the friction torque is ``-K_f * dq``.

    Raises
    ------
    ValueError
        Naming the field, for a wrong number of values, a value that is not a
        real number (text, complex, None), a non-finite value or one beyond
        :data:`~planar3dof.validation.MAGNITUDE_LIMIT`, a non-positive length or
        mass, a negative centre-of-mass distance, an inertia below ``m lc^2``, a
        negative ``g0`` or friction, or an ``e_g`` that is not a unit vector.

    Examples
    --------
    >>> p = ArmParams(l=(0.6, 0.4, 0.2))
    >>> p.lc
    (0.3, 0.2, 0.1)
    """

    l: Sequence[float] = (0.5, 0.5, 0.5)
    lc: Sequence[float] | None = None
    m: Sequence[float] = (3.0, 2.0, 1.0)
    I: Sequence[float] | None = None  # noqa: E741 (the lab's symbol)
    g0: float = 9.81
    e_g: Sequence[float] = (0.0, 1.0, 0.0)
    friction: Sequence[float] = (0.1, 0.1, 0.1)

    def __post_init__(self) -> None:
        l = _triple("l", self.l)
        m = _triple("m", self.m)
        lc = tuple(0.5 * li for li in l) if self.lc is None else _triple("lc", self.lc)
        if self.I is None:
            inertia = tuple(mi * li * li / 3.0 for mi, li in zip(m, l))
        else:
            inertia = _triple("I", self.I)
        e_g = _triple("e_g", self.e_g)
        friction = _triple("friction", self.friction)
        g0 = non_negative("g0", self.g0, "m/s^2")

        for name, values in (("l", l), ("m", m)):
            if min(values) <= 0.0:
                raise ValueError(f"{name} must be positive, got {values}")
        if min(lc) < 0.0:
            raise ValueError(f"lc must be non-negative, got {lc}")
        for i, (Ii, mi, lci) in enumerate(zip(inertia, m, lc)):
            if Ii < mi * lci * lci * (1.0 - 1e-12):
                raise ValueError(
                    f"I[{i}] = {Ii} is below m[{i}]*lc[{i}]**2 = {mi * lci * lci}: I is taken "
                    "about the joint axis, so it must include the parallel-axis term"
                )
        if abs(math.hypot(*e_g) - 1.0) > 1e-9:
            raise ValueError(f"e_g must be a unit vector, got {e_g} (norm {math.hypot(*e_g)})")
        if min(friction) < 0.0:
            raise ValueError(f"friction must be non-negative, got {friction}")

        for name, value in (("l", l), ("lc", lc), ("m", m), ("I", inertia), ("g0", g0),
                            ("e_g", e_g), ("friction", friction)):
            object.__setattr__(self, name, value)

    @cached_property
    def constants(self) -> _Constants:
        """Lumped constants of the closed-form model (private to the model code).

        ``zeta`` are the nine inertia combinations of appendix A, eq. (21), with
        the corrected ``zeta_1 = I_1 + m_2 l_1^2``. ``gravity`` holds
        ``m1 lc1 + (m2 + m3) l1``, ``m2 lc2 + m3 l2`` and ``m3 lc3``; ``weights``
        those times the components ``g0 e_g[1]`` and ``g0 e_g[0]`` of gravity.
        """
        l1, l2, _ = self.l
        lc1, lc2, lc3 = self.lc
        m1, m2, m3 = self.m
        I1, I2, I3 = self.I
        zeta = (
            I1 + m2 * l1**2,
            I2,
            m2 * l1 * lc2,
            I3 + m3 * (l1**2 + l2**2),
            m3 * l1 * lc3,
            m3 * l2 * lc3,
            m3 * l1 * l2,
            I3 + m3 * l2**2,
            I3,
        )
        gravity = (m1 * lc1 + (m2 + m3) * l1, m2 * lc2 + m3 * l2, m3 * lc3)
        gy, gx = self.g0 * self.e_g[1], self.g0 * self.e_g[0]
        weights = (tuple(k * gy for k in gravity), tuple(k * gx for k in gravity))
        return _Constants(zeta, gravity, weights)


def _triple(name: str, value: object) -> Triple:
    """``value`` as three finite real floats (:func:`~planar3dof.validation.vector`)."""
    return tuple(vector(name, value, 3).tolist())  # type: ignore[return-value]
