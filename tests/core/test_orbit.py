import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fourtle import OrbitTooLongError, Triangle, preset
from fourtle.core import exact
from fourtle.core.orbit import compute_orbit

from geometry_reference import classes_by_subdivision, exact_points, triple_shape


@pytest.mark.parametrize("name,K,N,case", [("T1", 15, 14, 1), ("T2", 11, 9, 3), ("T3", 8, 6, 3), ("T4", 4, 2, 3)])
def test_paper_triangles_K_and_ending(name, K, N, case):
    o = compute_orbit(preset(name).squared_edges)
    assert (o.K, o.first_nonobtuse, o.ending_case) == (K, N, case)
    assert all(c.obtuse for c in o.classes[:N]) and not o.classes[N].obtuse


def test_acute_gives_two_classes_and_right_gives_one():
    for angles in [(60, 60, 60), (80, 60, 40), (89.9, 45.05, 45.05), (70, 70, 40)]:
        o = compute_orbit(Triangle.from_angles(*angles).squared_edges)
        assert o.K == 2 and o.cycle_start == 0 and o.first_nonobtuse == 0 and o.ending_case == 3
    for name in ["right-isosceles", "30-60-90"]:
        o = compute_orbit(preset(name).squared_edges)
        assert o.K == 1 and o.ending_case == 2


def test_right_class_is_fixed_by_f():
    for t in [(2, 1, 1), (25, 16, 9), (13, 9, 4)]:
        assert exact.next_class(t) == t


def test_needle_K_grows_like_n_over_2():
    for n in (64, 256, 1000):
        t = Triangle.from_vertices([(0, 0), (1, 0), (1 / n, 1 / n)])
        K = compute_orbit(t.squared_edges).K
        assert abs(K - n / 2) <= 2 + n / 50, (n, K)


def test_needle_with_100000_classes():
    n = 200_000
    t = Triangle.from_vertices([(0, 0), (1, 0), (1 / n, 1 / n)])
    o = compute_orbit(t.squared_edges)
    assert 99_000 <= o.K <= 101_000
    # the exact invariant of SPEC §2: every class of the orbit has the same 16·Area²
    d = exact.area16(*o.classes[0].squared_edges)
    assert all(exact.area16(*c.squared_edges) == d for c in o.classes[:: 997])


def test_orbit_cap_raises_a_clear_error():
    t = Triangle.from_vertices([(0, 0), (1, 0), (1 / 4096, 1 / 4096)])
    with pytest.raises(OrbitTooLongError, match="more than 100 dissimilar"):
        compute_orbit(t.squared_edges, max_classes=100)


def test_orbit_is_exact_on_ties_isosceles_obtuse():
    # isosceles obtuse: b == c exactly; the orbit must not be confused by the tie
    o = compute_orbit(Triangle.from_squared_edges(3, 1, 1).squared_edges)
    assert [c.squared_edges for c in o.classes] == [(3, 1, 1), (1, 1, 1)]


# --------------------------------------------------------------------------- property tests
region_points = st.tuples(st.floats(0.0, 0.5), st.floats(0.02, 1.0)).filter(
    lambda p: (p[0] - 1) ** 2 + p[1] ** 2 <= 1 and p[1] > 0)


def float_orbit(x, y, max_len=400):
    """Float-only orbit from lengths (not squared integers); returns (angle list, K) or None."""
    r = sorted([1.0, math.hypot(x, y), math.hypot(1 - x, y)], reverse=True)
    seq = []
    for _ in range(max_len):
        r1, r2, r3 = r
        m = 0.5 * math.sqrt(max(2 * r2 * r2 + 2 * r3 * r3 - r1 * r1, 0.0))
        nxt = sorted([r2 / 2, r3 / 2, m], reverse=True)
        shape = (r[1] / r[0], r[2] / r[0])
        # a near tie (near-isosceles, near-right) could be decided either way in floats
        margins = [abs(nxt[0] - nxt[1]) / nxt[0], abs(nxt[1] - nxt[2]) / nxt[0],
                   abs(r1 * r1 - r2 * r2 - r3 * r3) / (r1 * r1)]
        if min(margins) < 1e-7:
            return None
        for i, s in enumerate(seq):
            if abs(s[0] - shape[0]) < 1e-9 and abs(s[1] - shape[1]) < 1e-9:
                return seq, i
        seq.append(shape)
        r = [v / nxt[0] for v in nxt]
    return None


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(region_points)
def test_exact_orbit_agrees_with_float_computation_away_from_ties(p):
    x, y = p
    res = float_orbit(x, y)
    assume(res is not None)
    seq, start = res
    o = compute_orbit(Triangle.from_vertices([(0, 0), (1, 0), (x, y)]).squared_edges)
    assert o.K == len(seq) and o.cycle_start == start
    for cls, (u, v) in zip(o.classes, seq):
        a, b, c = cls.squared_edges
        assert math.isclose(math.sqrt(b / a), u, rel_tol=1e-8) and math.isclose(math.sqrt(c / a), v, rel_tol=1e-8)


@settings(max_examples=40, deadline=None)
@given(st.tuples(st.integers(0, 64), st.integers(4, 64)).filter(lambda p: (p[0] - 128) ** 2 + p[1] ** 2 <= 128**2))
def test_exact_orbit_agrees_with_geometric_subdivision(p):
    # apex on a dyadic grid, ties (right, isosceles) included on purpose
    x, y = p[0] / 128, p[1] / 128
    t = Triangle.from_vertices([(0, 0), (1, 0), (x, y)])
    o = compute_orbit(t.squared_edges)
    shapes = classes_by_subdivision(exact_points(t.vertices))
    assert shapes == [triple_shape(c.squared_edges) for c in o.classes]


def test_geometric_subdivision_of_paper_triangles():
    for name in ["T1", "T2", "T3", "T4"]:
        # the preset's float layout, analysed exactly as those floats are
        t = Triangle.from_vertices(preset(name).vertices)
        o = compute_orbit(t.squared_edges)
        assert classes_by_subdivision(exact_points(t.vertices)) == [triple_shape(c.squared_edges) for c in o.classes]
