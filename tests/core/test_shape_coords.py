"""The shape editor's coordinates from the exact integers: (Re z, log10 Im z)."""

import math

import pytest

from fourtle import Triangle, preset
from fourtle.core import exact
from fourtle.core.shape_space import log_apex


@pytest.mark.parametrize("name", ["T1", "T2", "equilateral", "needle"])
def test_log_apex_is_the_apex(name):
    t = preset(name).squared_edges
    x, y = exact.normalized_apex(t)
    lx, lv = log_apex(t)
    assert lx == x and lv == pytest.approx(math.log10(y), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("height", [1e-6, 1e-200, 5e-324])
def test_log_apex_of_float_vertices_below_underflow(height):
    # (0,0), (1,0), (0.3, h) is normalized already: Im z = h, also where h² underflows
    x, v = log_apex(Triangle.from_vertices([(0, 0), (1, 0), (0.3, height)]).squared_edges)
    assert x == pytest.approx(0.3, rel=1e-15)
    assert v == pytest.approx(math.log10(height), rel=1e-12)
