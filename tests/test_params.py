import math

import pytest

from planar3dof import Arm, ArmParams


def test_defaults_are_documented_values():
    p = ArmParams()
    assert p.l == (0.5, 0.5, 0.5)
    assert p.lc == (0.25, 0.25, 0.25)
    assert p.m == (3.0, 2.0, 1.0)
    assert p.I == pytest.approx((3 * 0.25 / 3, 2 * 0.25 / 3, 1 * 0.25 / 3))
    assert p.g0 == 9.81
    assert p.e_g == (0.0, 1.0, 0.0)
    assert min(p.friction) > 0.0
    assert sum(p.l) == pytest.approx(1.5)  # reach assumed by Tasks 11 and 13


def test_derived_defaults_follow_given_lengths_and_masses():
    p = ArmParams(l=(0.6, 0.4, 0.2), m=(2.0, 1.0, 0.5))
    assert p.lc == pytest.approx((0.3, 0.2, 0.1))
    assert p.I == pytest.approx((2.0 * 0.36 / 3, 0.16 / 3, 0.5 * 0.04 / 3))


def test_frozen_and_hashable():
    p = ArmParams()
    with pytest.raises(AttributeError):
        p.l = (1.0, 1.0, 1.0)
    assert hash(p) == hash(ArmParams())


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"l": (0.5, 0.5)}, "l"),
        ({"l": (0.5, 0.0, 0.5)}, "l"),
        ({"l": (0.5, -1.0, 0.5)}, "l"),
        ({"l": (0.5, math.nan, 0.5)}, "l"),
        ({"l": "abc"}, "l"),
        ({"m": (1.0, 0.0, 1.0)}, "m"),
        ({"m": (1.0, 1.0, math.inf)}, "m"),
        ({"lc": (0.25, -0.1, 0.25)}, "lc"),
        ({"lc": (0.25, 0.25)}, "lc"),
        ({"I": (0.01, 0.5, 0.5)}, r"I\[0\]"),
        ({"I": (1.0, 1.0, 1.0, 1.0)}, "I"),
        ({"g0": -9.81}, "g0"),
        ({"g0": math.nan}, "g0"),
        ({"g0": "x"}, "g0"),
        ({"e_g": (0.0, 2.0, 0.0)}, "e_g"),
        ({"e_g": (0.0, 1.0)}, "e_g"),
        ({"friction": (0.1, -0.1, 0.1)}, "friction"),
        ({"friction": 0.1}, "friction"),
    ],
)
def test_invalid_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ArmParams(**kwargs)


def test_inertia_equal_to_point_mass_is_allowed():
    ArmParams(l=(1, 1, 1), lc=(0.5, 0.5, 0.5), m=(1, 1, 1), I=(0.25, 0.25, 0.25))


def test_arm_rejects_non_params():
    with pytest.raises(ValueError, match="params"):
        Arm({"l": (1, 1, 1)})
