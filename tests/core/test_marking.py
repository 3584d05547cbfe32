"""Marking elements for local refinement (issue 11 part 2): criteria and indicators."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fourtle.core import marking
from fourtle.core.errors import FourtleError
from fourtle.io.indicator import read_indicator
from fourtle.io.mesh_read import from_arrays

# two triangles of the unit square and a far one
PTS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [5.0, 5.0], [6.0, 5.0], [5.0, 5.1]])
TRI = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6]])


def test_circle_marks_elements_that_meet_it_even_when_smaller_than_them():
    # a tiny disc inside element 0 only (below the diagonal y = x)
    assert marking.near_point(PTS, TRI, 0.6, 0.2, 1e-6).tolist() == [True, False, False]
    # a disc around a point off the mesh reaching the edge x = 1 of element 0 only
    assert marking.near_point(PTS, TRI, 1.5, 0.5, 0.5).tolist() == [True, False, False]
    assert marking.near_point(PTS, TRI, 1.5, 0.5, 0.49).tolist() == [False, False, False]
    # on the shared diagonal: both
    assert marking.near_point(PTS, TRI, 0.5, 0.5, 0.0).tolist() == [True, True, False]


def test_box_intersection_is_exact_about_separating_edges():
    # a box in the upper-left corner, above the diagonal: element 1 only, although its bounding box
    # overlaps element 0's
    assert marking.in_box(PTS, TRI, 0.05, 0.8, 0.15, 0.95).tolist() == [False, True, False]
    # corners given in any order; the far element
    assert marking.in_box(PTS, TRI, 7, 7, 5.5, 5.02).tolist() == [False, False, True]
    assert marking.in_box(PTS, TRI, 2, 2, 3, 3).tolist() == [False, False, False]


def test_angle_below_uses_the_rounded_exact_angle():
    ang = np.array([45.0, 30.000000000001, 29.99, 5.0])
    assert marking.angle_below(ang, 30).tolist() == [False, False, True, True]
    with pytest.raises(FourtleError, match="between 0 and 60"):
        marking.angle_below(ang, 75)


def test_indicator_threshold_and_worst_fraction():
    v = np.array([0.1, 0.9, 0.5, 0.9, 0.2])
    assert marking.by_indicator(v, threshold=0.5).tolist() == [False, True, False, True, False]
    # the worst 40 % of 5 elements is 2: the two largest, ties by element number
    assert marking.by_indicator(v, fraction=0.4).tolist() == [False, True, False, True, False]
    assert marking.by_indicator(v, fraction=0.5).tolist() == [False, True, True, True, False]
    assert marking.by_indicator(v, fraction=1.0).all()
    with pytest.raises(FourtleError, match="one of them"):
        marking.by_indicator(v)
    with pytest.raises(FourtleError, match=r"not in \(0, 1\]"):
        marking.by_indicator(v, fraction=1.5)
    with pytest.raises(FourtleError, match="element 2 is nan"):
        marking.by_indicator([0, 1, math.nan], threshold=0)


def test_indicator_files(tmp_path):
    import meshio

    mesh_path = tmp_path / "m.vtu"
    pts3 = np.column_stack([PTS, np.zeros(len(PTS))])
    meshio.Mesh(pts3, [("triangle", TRI)], cell_data={"error": [np.array([0.3, 0.1, 0.7])]}).write(mesh_path)
    mesh = from_arrays(PTS, TRI, path=str(mesh_path))
    assert read_indicator("error", mesh).tolist() == [0.3, 0.1, 0.7]
    with pytest.raises(FourtleError, match="no cell-data field 'eta'; its cell-data fields are error"):
        read_indicator("eta", mesh)
    np.save(tmp_path / "eta.npy", np.array([1.0, 2.0, 3.0]))
    assert read_indicator(str(tmp_path / "eta.npy"), mesh).tolist() == [1.0, 2.0, 3.0]
    np.save(tmp_path / "short.npy", np.array([1.0, 2.0]))
    with pytest.raises(FourtleError, match="has 2 values, but the mesh has 3 elements"):
        read_indicator(str(tmp_path / "short.npy"), mesh)
    (tmp_path / "eta.csv").write_text("id,eta\n0,5\n1,6\n2,7\n")
    assert read_indicator(str(tmp_path / "eta.csv"), mesh, column="eta").tolist() == [5, 6, 7]
    with pytest.raises(FourtleError, match="no column 'x'; its columns are id, eta"):
        read_indicator(str(tmp_path / "eta.csv"), mesh, column="x")
    (tmp_path / "bad.csv").write_text("1\n2\nthree\n")
    with pytest.raises(FourtleError, match="line 3: 'three' is not a number"):
        read_indicator(str(tmp_path / "bad.csv"), mesh)


# ---------------------------- issue 17 items 5, 6: regions and meshes at the ends of the float range
@pytest.mark.parametrize("k", [0, 1000, 1020, -1000, -1060])
def test_circle_and_box_mark_the_same_elements_at_any_power_of_two(k):
    s = math.ldexp(1.0, k)
    want_c = marking.near_point(PTS, TRI, 1.0, 0.5, 0.25)
    want_b = marking.in_box(PTS, TRI, 4.0, 4.0, 5.5, 5.01)
    assert want_c.tolist() == [True, False, False] and want_b.tolist() == [False, False, True]
    # the points as given, and as U · 2^e with U below 1 (what rivara.unit_points gives)
    assert marking.near_point(PTS * s, TRI, 1.0 * s, 0.5 * s, 0.25 * s).tolist() == want_c.tolist()
    assert marking.in_box(PTS * s, TRI, 4.0 * s, 4.0 * s, 5.5 * s, 5.01 * s).tolist() == want_b.tolist()
    U, e = PTS / 8, 3 + k
    assert marking.near_point(U, TRI, 1.0 * s, 0.5 * s, 0.25 * s, exp=e).tolist() == want_c.tolist()


def test_a_region_far_beyond_the_mesh_marks_nothing_without_overflow():
    # squares of 1e308 overflow: the region and the mesh are compared in units of the largest
    assert not marking.near_point(PTS, TRI, 1e308, 1e308, 1.0).any()
    assert marking.near_point(PTS, TRI, 1e308, 1e308, 1.5e308).all()
    assert not marking.in_box(PTS, TRI, 1e308, 1e308, 1.7e308, 1.7e308).any()
    assert marking.in_box(PTS, TRI, -1.7e308, -1.7e308, 1.7e308, 1.7e308).all()
    tiny = PTS * 1e-320
    assert marking.near_point(tiny, TRI, 1e-320, 0.5e-320, 0.25e-320).tolist() == [True, False, False]
