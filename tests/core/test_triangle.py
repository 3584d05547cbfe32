import math

import pytest

from fourtle import DegenerateTriangleError, FourtleError, InvalidInputError, Triangle, preset, presets


def test_from_vertices_is_exact_for_float_coordinates():
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.3, 0.05)])
    a, b, c = t.squared_edges
    # 0.3 and 0.05 are dyadic rationals; the integer triple is proportional to the true squares
    from fractions import Fraction as F

    x, y = F(0.3), F(0.05)
    true = sorted([F(1), x * x + y * y, (1 - x) ** 2 + y * y], reverse=True)
    assert F(b, a) == true[1] / true[0] and F(c, a) == true[2] / true[0]
    assert t.obtuse and not t.right


def test_right_triangle_from_grid_vertices_is_exactly_right():
    t = Triangle.from_vertices([(0, 0), (0.1, 0), (0, 0.3)])
    assert t.right and not t.obtuse


def test_from_angles_any_order_and_rescaled():
    t1 = Triangle.from_angles(1.95, 145.455, 32.595)
    t2 = Triangle.from_angles(145.455, 32.595, 1.95)
    assert t1.squared_edges == t2.squared_edges
    g, b, a = Triangle.from_angles(2, 1, 1).angles_deg  # sums to 4, rescaled to 90/45/45
    assert (round(g, 9), round(b, 9), round(a, 9)) == (90, 45, 45)


def test_from_angles_keeps_typed_symmetry_exactly():
    assert Triangle.from_angles(90, 45, 45).squared_edges == (2, 1, 1)
    assert Triangle.from_angles(90, 60, 30).right
    assert Triangle.from_angles(60, 60, 60).squared_edges == (1, 1, 1)
    a, b, c = Triangle.from_angles(100, 40, 40).squared_edges
    assert b == c and a > b + c


@pytest.mark.parametrize(
    "pts",
    [[(0, 0), (1, 1), (2, 2)], [(0, 0), (0, 0), (1, 0)], [(1e-300, 0), (2e-300, 0), (3e-300, 0)]],
)
def test_degenerate_vertices_raise_clear_error(pts):
    with pytest.raises(DegenerateTriangleError, match="degenerate"):
        Triangle.from_vertices(pts)


@pytest.mark.parametrize("bad", [math.nan, math.inf, "x", None])
def test_non_finite_coordinates_raise(bad):
    with pytest.raises(InvalidInputError):
        Triangle.from_vertices([(0, 0), (1, 0), (bad, 1)])


@pytest.mark.parametrize("angles", [(0, 90, 90), (-1, 100, 81), (180, 0.0, 0.0), (1, 2)])
def test_bad_angles_raise(angles):
    with pytest.raises(FourtleError):
        Triangle.from_angles(*angles)


def test_wrong_shapes_raise():
    with pytest.raises(InvalidInputError):
        Triangle.from_vertices([(0, 0), (1, 0)])
    with pytest.raises(InvalidInputError):
        Triangle.from_vertices([(0, 0, 0), (1, 0, 0), (0, 1, 0)])


def test_from_squared_edges_layout_is_normalized():
    t = Triangle.from_squared_edges(4, 3, 1)
    (x0, y0), (x1, y1), (x, y) = t.vertices
    assert (x0, y0, x1, y1) == (0, 0, 1, 0)
    assert x <= 0.5 and y > 0
    assert math.isclose(x * x + y * y, 1 / 4) and math.isclose((x - 1) ** 2 + y * y, 3 / 4)
    assert t.right


def test_tiny_triangle_keeps_relative_precision():
    t = Triangle.from_vertices([(0, 0), (1e-200, 0), (0.5e-200, 1e-205)])
    g, b, a = t.angles_deg
    assert a == pytest.approx(b) and g == pytest.approx(180 - 2 * a)
    assert a == pytest.approx(math.degrees(math.atan(2e-5)), rel=1e-9)


def test_presets_all_load_and_paper_ones_match_their_angles():
    ps = presets()
    assert {"T1", "T2", "T3", "T4", "equilateral", "right-isosceles", "30-60-90", "needle"} <= set(ps)
    assert preset("t1").angles_deg == pytest.approx((145.455, 32.595, 1.950), abs=1e-9)
    assert preset("30-60-90").right and preset("right-isosceles").squared_edges == (2, 1, 1)
    assert preset("equilateral").squared_edges == (1, 1, 1)
    with pytest.raises(InvalidInputError, match="choose one of"):
        preset("T9")


def test_with_vertex_moves_one_vertex():
    t = preset("T1")
    u = t.with_vertex(2, (0.5, 0.5))
    assert u.vertices[2] == (0.5, 0.5) and u.vertices[:2] == t.vertices[:2]
    with pytest.raises(DegenerateTriangleError):
        t.with_vertex(2, (0.25, 0.0))
