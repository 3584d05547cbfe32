"""Published claims that fail for real triangles, each confirmed by an independent computation."""

import math

from fourtle import Triangle, analyze

from geometry_reference import classes_by_subdivision, exact_points


def test_theorem5_improved_bound_fails_for_a_mildly_obtuse_triangle():
    # gamma0 - 90° < alpha0, so eq. (2) gives floor(...) + 2 = 2, but the orbit ends in case 3
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.19165579602122307, 0.27859604544937611)])
    a = analyze(t, 0)
    b = a.bounds["improved_bound"]
    assert (b.value, b.observed, b.holds) == (2, 3, False)
    g, _, al = t.angles_deg
    assert 0 < g - 90 < al and a.ending_case == 3
    # independent: rational geometric subdivision finds three shapes
    assert len(classes_by_subdivision(exact_points(t.vertices))) == 3


def test_eq10_beta_upper_bound_fails_when_the_shortest_edge_is_long():
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.3, 0.05)])
    a = analyze(t, 0)
    b = a.bounds["beta_upper"]
    assert b.hypothesis_met and not b.holds
    g0, b0, a0 = t.angles
    bound = math.degrees(math.atan(math.sin(b0) * math.sin(g0) / math.sin(a0)))
    worst = max(c.angles_deg[1] for c in a.classes if c.obtuse)
    assert worst > bound + 10  # far from any rounding
    # the paper's derivation assumes y >= |AC|, i.e. sin a0 / sin g0 <= sin b0, which fails here
    assert math.sin(a0) / math.sin(g0) > math.sin(b0)
