import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof.angles import wrap_angle


@settings(deadline=None)
@given(st.floats(-1e4, 1e4))
def test_wrapped_angle_is_in_range_and_equivalent(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_edges_and_arrays():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi / 2) == -math.pi / 2
    np.testing.assert_allclose(wrap_angle([0.0, 2 * math.pi, -0.5]), [0.0, 0.0, -0.5], atol=1e-15)


def test_one_configuration_wraps_to_the_same_floats_as_the_array_formula():
    """The float path for up to three angles gives the bits of pi - mod(pi - a, 2 pi)."""
    from planar3dof.angles import _wrap

    rng = np.random.default_rng(3)
    values = np.concatenate([rng.uniform(-30.0, 30.0, 3000), rng.standard_normal(300) * 1e8,
                             [0.0, -0.0, np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 2 * np.pi,
                              np.nextafter(np.pi, 4.0), 1e100, -1e100]])
    expected = np.pi - np.mod(np.pi - values, 2.0 * np.pi)
    single = np.array([_wrap(np.array(v)) for v in values])
    triples = np.array([_wrap(v) for v in values[:3300].reshape(-1, 3)]).ravel()
    assert single.tobytes() == expected.tobytes()
    assert triples.tobytes() == expected[:3300].tobytes()
    assert isinstance(_wrap(np.array(0.5)), float) and _wrap(np.zeros((1, 3))).shape == (1, 3)
