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
