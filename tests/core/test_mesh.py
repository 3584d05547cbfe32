import warnings
from fractions import Fraction

import mesh_reference as ref
import numpy as np
import pytest

from fourtle import LevelTooLargeError, Triangle, preset, refine
from fourtle.core import exact
from fourtle.core import mesh as mesh_mod
from fourtle.core.orbit import compute_orbit


def exact_face_triples(t, mesh):
    """Squared edges of every face, exactly, from the vertices' rational coordinates."""
    n = 1 << mesh.level
    v = [tuple(Fraction(c) for c in p) for p in t.vertices]
    # mesh points are v0 + (i/n)(v1 - v0) + (j/n)(v2 - v0); recover (i, j) from the point order
    w = n + 1
    ij = [(i, j) for i in range(w) for j in range(w - i)]
    pts = [(v[0][0] + Fraction(i, n) * (v[1][0] - v[0][0]) + Fraction(j, n) * (v[2][0] - v[0][0]),
            v[0][1] + Fraction(i, n) * (v[1][1] - v[0][1]) + Fraction(j, n) * (v[2][1] - v[0][1])) for i, j in ij]
    out = []
    for f in mesh.faces:
        p = [pts[k] for k in f]
        sq = lambda a, b: (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2  # noqa: E731
        out.append((sq(p[0], p[1]), sq(p[1], p[2]), sq(p[0], p[2])))
    return out, pts


@pytest.mark.parametrize("name", ["T1", "T4", "30-60-90", "equilateral"])
def test_face_labels_are_the_exact_classes_and_roles_hold(name):
    t = Triangle.from_vertices(preset(name).vertices)
    o = compute_orbit(t.squared_edges)
    mesh = refine(t, 4)
    triples, pts = exact_face_triples(t, mesh)
    for (pq, qx, px), lab in zip(triples, mesh.labels):
        cls = o.classes[lab].squared_edges
        s = sorted((pq, qx, px), reverse=True)
        # similar to the class: proportional sorted squared edges
        assert s[1] * cls[0] == s[0] * cls[1] and s[2] * cls[0] == s[0] * cls[2]
        # role order (P, Q, X): PQ longest, PX second
        assert pq == s[0] and px == s[1]
    # the float points are the rational ones rounded
    assert np.allclose(mesh.points, np.array([[float(x), float(y)] for x, y in pts]))


@pytest.mark.parametrize("level", [0, 1, 3, 6])
def test_indexed_mesh_is_conforming_and_shares_vertices(level):
    mesh = refine(preset("T2"), level)
    n = 1 << level
    assert mesh.faces.dtype == np.int32 and mesh.labels.dtype == np.int32 and mesh.points.dtype == np.float64
    assert mesh.faces.shape == (4**level, 3) and mesh.points.shape == ((n + 1) * (n + 2) // 2, 2)
    assert np.array_equal(np.unique(mesh.faces), np.arange(len(mesh.points)))  # every point used
    e = np.sort(np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [0, 2]]]), axis=1)
    _, mult = np.unique(e, axis=0, return_counts=True)
    boundary = (mult == 1).sum()
    assert set(mult.tolist()) <= {1, 2} and boundary == 3 * n  # conforming: interior edges shared by 2
    # faces tile the triangle: areas are equal and sum to the triangle's area
    p = mesh.points[mesh.faces]
    u, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
    (x0, y0), (x1, y1), (x2, y2) = preset("T2").vertices
    total = 0.5 * abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))
    assert np.allclose(area, total / 4**level, rtol=1e-6) and np.isclose(area.sum(), total)


def test_level_too_large_is_refused_with_estimate():
    with pytest.raises(LevelTooLargeError, match="MiB"):
        refine(preset("T1"), 12, max_bytes=100 << 20)
    with pytest.raises(LevelTooLargeError):
        refine(preset("T1"), 40)


def test_labels_follow_class_order_at_each_level():
    o = compute_orbit(preset("T1").squared_edges)
    for m in range(6):
        present = sorted(set(refine(preset("T1"), m).labels.tolist()))
        assert present == list(range(min(m, o.K - 1) + 1))


def test_right_triangle_mesh_has_one_class():
    mesh = refine(preset("30-60-90"), 5)
    assert set(mesh.labels.tolist()) == {0}
    assert exact.is_right(preset("30-60-90").squared_edges)


# ---- the fast descent (issue 20 item 4) against the code it replaced (tests/core/mesh_reference.py)

SHAPES = {
    "T1": lambda: preset("T1"),
    "T2": lambda: preset("T2"),
    "needle": lambda: Triangle.from_vertices([(0, 0), (1, 0), (0.0005, 0.0005)]),
    "right": lambda: preset("30-60-90"),
    "equilateral": lambda: preset("equilateral"),
    "two classes": lambda: Triangle.from_vertices([(0.0, 0.0), (1.0, 0.0), (0.3, 0.8)]),
    # no vertex at the origin (the presets start at (0, 0): their v0 term is zero)
    "off origin": lambda: Triangle.from_vertices([(0.1, -2.3), (3.7, 0.4), (-1.1, 1.9)]),
    "tiny, reversed": lambda: Triangle.from_vertices([(3e-300, 1e-300), (-2e-300, 5e-301), (1e-301, -4e-300)]),
}


def assert_same_mesh(a, b):
    for name in ("points", "faces", "labels"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name  # bit for bit (points: also the signs of zeros)
        assert y.flags.c_contiguous and y.flags.owndata, name
    assert a.level == b.level


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_refine_equals_the_reference_at_levels_0_to_10(name):
    t = SHAPES[name]()
    o = compute_orbit(t.squared_edges)
    for level in range(11):
        assert_same_mesh(ref.refine(t, level, orbit=o), refine(t, level, orbit=o))


def test_small_chunks_and_point_blocks_change_nothing(monkeypatch):
    # chunks of the subgrid pass that cut class segments, and point rectangles of a few rows
    t = preset("T1")
    want = {level: ref.refine(t, level) for level in (0, 1, 2, 3, 6)}
    for chunk, rows in ((1, 1), (7, 3), (100, 5)):
        monkeypatch.setattr(mesh_mod, "_CHUNK", chunk)
        monkeypatch.setattr(mesh_mod, "_ROWS", rows)
        for level, m in want.items():
            assert_same_mesh(m, refine(t, level))


@pytest.mark.parametrize("level", [0, 3, 7])
def test_extreme_coordinates_equal_the_reference_without_overflow_warnings(level):
    # the rows' thrown-away tails may overflow; the points themselves never do
    big = 1.7976931348623157e308
    t = Triangle.from_vertices([(-big, -big), (big, -big / 2), (0.0, big)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = refine(t, level)
    assert np.isfinite(m.points).all()
    assert_same_mesh(ref.refine(t, level), m)


def test_grid_coordinates_equal_the_reference():
    for level in (0, 1, 5):
        assert mesh_mod.grid_coordinates(level).tobytes() == ref.grid_coordinates(level).tobytes()
