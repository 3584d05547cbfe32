"""Angles, layouts and bounds stay accurate and finite for extreme valid triangles (issue 8)."""

import json
import math
from fractions import Fraction

import pytest

from fourtle import DegenerateTriangleError, FourtleError, Triangle, analyze
from fourtle.core import exact


def test_tiny_angle_of_a_right_triangle_is_exact_not_zero():
    t = Triangle.from_vertices([(0, 0), (1, 0), (0, 1e-200)])
    g, b, a = t.angles
    assert g == math.pi / 2  # exactly right
    assert a == pytest.approx(1e-200, rel=1e-9) and a > 0
    assert b == pytest.approx(math.pi / 2 - 1e-200, rel=1e-15)


@pytest.mark.parametrize("y", [1e-150, 1e-160, 1e-170, 1e-250, 1e-300, 1e-307])
def test_needle_angles_far_below_1e154_keep_relative_precision(y):
    # isosceles needle on the longest edge: alpha = beta = atan(2y), gamma = pi - 2 alpha
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.5, y)])
    g, b, a = t.angles
    assert a == pytest.approx(2 * y, rel=1e-12) and b == a
    assert g > 3.14 and sum(t.angles) == pytest.approx(math.pi, rel=1e-15)


def test_subnormal_needle_has_a_positive_angle():
    t = Triangle.from_vertices([(0, 0), (1, 0), (0, 5e-324)])
    assert min(t.angles) > 0
    t = Triangle.from_vertices([(-1e308, 0), (1e308, 0), (0, 1e-300)])  # alpha ~ 1e-608
    assert min(t.angles) == exact.TINIEST  # below every float: reported as the smallest one, never 0


def test_sqrt_ratio_matches_exact_value_for_huge_and_tiny_ratios():
    for n, d in [(2, 1), (1, 3), (10**800, 7), (7, 10**800), (3 * 10**4500, 10**4400), (1, 10**600)]:
        got = exact.sqrt_ratio(n, d)
        # compare with an exact rational square root bound: (got*(1±1e-15))² brackets n/d
        if got == 0.0 or got == math.inf:
            assert (n / 10**300 < d) if got == 0.0 else (n > d * 10**300)
            continue
        lo, hi = Fraction(got) * (1 - Fraction(1, 10**15)), Fraction(got) * (1 + Fraction(1, 10**15))
        assert lo * lo <= Fraction(n, d) <= hi * hi


def test_huge_squared_edges_give_a_layout_and_angles_without_overflow():
    t = Triangle.from_squared_edges(10**400, 10**400, 1)
    g, b, a = t.angles
    assert a == pytest.approx(1e-200, rel=1e-9)
    assert t.vertices[2][1] == pytest.approx(1e-200, rel=1e-9)
    big = Triangle.from_squared_edges(3 * 10**4400, 2 * 10**4400, 10**4400)  # 4 401 digits
    assert big.right and big.angles_deg == pytest.approx((90, 54.7356103172, 35.2643896828))
    x, y = big.vertices[2]
    assert x == pytest.approx(1 / 3) and y == pytest.approx(math.sqrt(2) / 3)


NEAR_180 = [(179.999, 0.0005, 0.0005), (179.9999, 0.00005, 0.00005), (179.99998, 1e-5, 1e-5),
            (0.006, 1e-9, 45), (150, 30, 1e-13), (3.37e16, 90, 90), (1e307, 1e307, 1e307),
            (145.455, 32.595, 1.95), (90, 60, 30), (2, 1, 1), (100, 40, 40), (1, 1e-20, 1e-20)]


@pytest.mark.parametrize("angles", NEAR_180)
def test_from_angles_is_accurate_to_1e9_relative(angles):
    fr = [Fraction(x) for x in angles]
    want = sorted((float(x * 180 / sum(fr)) for x in fr), reverse=True)
    got = Triangle.from_angles(*angles).angles_deg
    for g, w in zip(got, want):
        assert abs(g - w) <= 1e-9 * w


def test_from_angles_150_30_tiny_is_not_162():
    g, b, a = Triangle.from_angles(150, 30, 1e-13).angles_deg
    assert g == pytest.approx(150, rel=1e-12) and a == pytest.approx(1e-13, rel=1e-9)


def test_from_angles_keeps_symmetry_near_degenerate():
    t = Triangle.from_angles(179.99998, 1e-5, 1e-5)
    a, b, c = t.squared_edges
    assert b == c  # exactly isosceles
    t = Triangle.from_angles(1e-10, 90, 90)  # two equal largest angles
    a, b, c = t.squared_edges
    assert a == b and t.angles_deg[2] == pytest.approx(1e-10, rel=1e-9)
    assert Triangle.from_angles(90, 89.99999, 1e-5).right


@pytest.mark.parametrize("angles", [(1e308, 0.004, 1e308), (5e-324, 1, 1), (1e308, 1e-308, 1e-308)])
def test_from_angles_unrepresentable_is_a_clear_error(angles):
    with pytest.raises(DegenerateTriangleError, match="too small"):
        Triangle.from_angles(*angles)


@pytest.mark.parametrize("angles", [(10**400, 1, 1), (10**5000, 10**5000, 10**5000)])
def test_from_angles_takes_huge_integers(angles):
    try:
        t = Triangle.from_angles(*angles)
    except DegenerateTriangleError:
        return
    assert all(x > 0 for x in t.angles)


@pytest.mark.parametrize("verts", [
    [(0, 0), (1, 0), (0.5, 1e-200)], [(0, 0), (1, 0), (0, 5e-324)], [(0, 0), (1, 0), (0, 1e-200)],
    [(0, 0), (1e308, 0), (1e308, 1e-300)], [(0, 0), (1, 0), (0.25, 1e-300)],
])
def test_bounds_of_extreme_triangles_are_values_and_json(verts):
    try:
        a = analyze(Triangle.from_vertices(verts), 2)
    except FourtleError as e:  # a needle whose orbit is too long is refused, never a crash
        assert "dissimilar" in str(e)
        return
    doc = a.to_json()
    json.dumps(doc, allow_nan=False)
    ri = a.bounds["ri_bound"]
    assert isinstance(ri.value, int) and ri.holds == (a.K <= ri.value)


def test_ri_bound_of_a_needle_is_its_exact_huge_integer():
    a = analyze(Triangle.from_vertices([(0, 0), (1, 0), (0.5, 1e-200)]), 0)
    ri = a.bounds["ri_bound"].value
    alpha = a.classes[0].angles[2]
    # (gamma0 - pi/3)/alpha0 + 1 with gamma0 ~ pi: about (2pi/3)/2e-200
    assert ri == pytest.approx((a.classes[0].angles[0] - math.pi / 3) / alpha, rel=1e-12)
    assert a.bounds["ri_bound"].holds


def _bracket_ok(theta: float, d: int, x: int, rel: float = 1e-12) -> bool:
    """tan(θ(1-rel))² <= d/x² <= tan(θ(1+rel))², decided exactly on rationals."""
    lo, hi = math.tan(theta * (1 - rel)), math.tan(theta * (1 + rel))
    return Fraction(lo) ** 2 <= Fraction(d, x * x) <= Fraction(hi) ** 2


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(st.floats(-0.5, 1.5), st.floats(1e-300, 10), st.integers(-320, 300), st.integers(-320, 300))
def test_angles_are_accurate_for_every_scale(x, y, ex, ey):
    # apex (x·10^ex, y·10^ey) over the edge [0, 1]: angles from 1e-600 to pi, integers of thousands of bits
    px, py = x * 10.0**ex, y * 10.0**ey
    if not (math.isfinite(px) and math.isfinite(py)) or py == 0:
        return
    try:
        t = Triangle.from_vertices([(0, 0), (1, 0), (px, py)])
    except FourtleError:
        return
    a, b, c = t.squared_edges
    d = exact.area16(a, b, c)
    for theta, xx in zip(t.angles, (b + c - a, a + c - b, a + b - c)):
        assert theta > 0
        if xx == 0:
            assert theta == math.pi / 2
        elif theta >= 1e-300 and abs(theta - math.pi / 2) > 1e-6 and (xx > 0 or math.pi - theta > 1e-3):
            small = theta if xx > 0 else math.pi - theta  # atan(√d/|x|); an obtuse one is checked
            # through its supplement only where that keeps its precision (the sum checks the rest)
            assert _bracket_ok(small, d, abs(xx)), (px, py, t.angles)
    assert abs(sum(t.angles) - math.pi) <= 1e-15 * math.pi
