"""core.raster: the face of the level-m mesh holding a point, by exact descent of the 4T-LE tree."""

from fractions import Fraction

import numpy as np
import pytest

from fourtle import Triangle, analyze, preset, refine
from fourtle.core import exact
from fourtle.core.raster import locate, outline_level


def face_of_points(mesh, x, y):
    """Brute force: index of the refined mesh's face holding each point (strictly inside)."""
    tri = mesh.points[mesh.faces]  # (F, 3, 2)
    out = np.full(x.size, -1)
    for i, (px, py) in enumerate(zip(x, y)):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        d1 = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (b[:, 1] - a[:, 1]) * (px - a[:, 0])
        d2 = (c[:, 0] - b[:, 0]) * (py - b[:, 1]) - (c[:, 1] - b[:, 1]) * (px - b[:, 0])
        d3 = (a[:, 0] - c[:, 0]) * (py - c[:, 1]) - (a[:, 1] - c[:, 1]) * (px - c[:, 0])
        hit = np.flatnonzero(((d1 > 0) & (d2 > 0) & (d3 > 0)) | ((d1 < 0) & (d2 < 0) & (d3 < 0)))
        if hit.size == 1:
            out[i] = hit[0]
    return out


@pytest.mark.parametrize("name", ["T1", "T2", "T4", "needle", "right-isosceles", "equilateral"])
@pytest.mark.parametrize("level", [0, 1, 2, 5])
def test_every_face_centroid_gets_its_faces_class(name, level):
    t = preset(name)
    m = refine(t, level)
    c = m.points[m.faces].mean(axis=1)
    loc = locate(t, analyze(t, 0).orbit, level, c[:, 0], c[:, 1])
    assert loc.inside.all()
    assert (loc.labels == m.labels).all()
    assert np.unique(loc.ids).size == m.n_faces  # one id per face


@pytest.mark.parametrize("name", ["T1", "T3"])
def test_random_points_against_the_refined_mesh(name):
    t = preset(name)
    m = refine(t, 4)
    rng = np.random.default_rng(1)
    v = np.asarray(t.vertices)
    w = rng.dirichlet((1, 1, 1), 400)
    pts = w @ v
    face = face_of_points(m, pts[:, 0], pts[:, 1])
    loc = locate(t, analyze(t, 0).orbit, 4, pts[:, 0], pts[:, 1])
    ok = face >= 0  # points exactly on an edge are skipped by the brute force
    assert ok.sum() > 390
    assert (loc.labels[ok] == m.labels[face[ok]]).all()
    # points in one face share its id, points in different faces do not
    ids = loc.ids[ok]
    f = face[ok]
    for a in np.unique(f):
        assert np.unique(ids[f == a]).size == 1


def exact_descent(triangle, orbit, level, lam):
    """The same descent with Fractions: the reference the int64 arithmetic must match."""
    ra = [exact.roles(2 * b + 2 * c - a, b, c) for a, b, c in orbit.triples]
    rb = [exact.roles(2 * b + 2 * c - a, c, b) for a, b, c in orbit.triples]
    lp, lq, lx = lam
    j = 0
    half = Fraction(1, 2)
    for _ in range(level):
        if lp >= half:
            lp, lq, lx = 2 * lp - 1, 2 * lq, 2 * lx
        elif lq >= half:
            lp, lq, lx = 2 * lp, 2 * lq - 1, 2 * lx
        else:
            if lp >= lq:
                base, r = (2 * lq, lx - lp + lq, 2 * (lp - lq)), ra[j]
            else:
                base, r = (2 * lp, lx - lq + lp, 2 * (lq - lp)), rb[j]
            lp, lq, lx = (base[k] for k in r)
            j = orbit.next_index(j)
    return j


def test_deep_levels_are_exact():
    t = preset("T1")
    o = analyze(t, 0).orbit
    rng = np.random.default_rng(7)
    p, q, x = t.roles()
    v = np.asarray(t.vertices)
    for _ in range(30):
        w = rng.dirichlet((1, 1, 1))
        pt = w[0] * v[p] + w[1] * v[q] + w[2] * v[x]
        from fourtle.core.raster import barycentric
        n = barycentric(t, np.array([pt[0]]), np.array([pt[1]]))[0]
        lam = tuple(Fraction(int(k), 1 << 60) for k in n)
        for level in (20, 45, 70):
            got = locate(t, o, level, [pt[0]], [pt[1]]).labels[0]
            assert got == exact_descent(t, o, level, lam)


def test_outside_points_are_marked():
    t = preset("T1")
    loc = locate(t, analyze(t, 0).orbit, 3, [5.0, -1.0], [5.0, 0.0])
    assert not loc.inside.any() and (loc.labels == -1).all()


def test_outline_level_follows_the_on_screen_size():
    assert outline_level(9, 600) == 6  # 600 / 2^6 ≈ 9 px; 2^7 would be 4.7 px
    assert outline_level(3, 600) == 3
    assert outline_level(9, 4) is None


@pytest.mark.parametrize("k", [-1070, -900, 0, 900, 1000])
def test_locate_is_the_same_at_every_power_of_two_scale(k):
    """A triangle scaled by 2^k (exact) is drawn as the unit one: no overflow at 1e300, nothing
    vanishing at 1e-320 (the mesh view drew such triangles with RuntimeWarnings and no pixels)."""
    import warnings

    t = preset("T1")
    a = analyze(t, 8)
    rng = np.random.default_rng(k + 2000)
    x, y = rng.uniform(-0.1, 1.1, 400), rng.uniform(-0.05, 0.1, 400)
    base = locate(t, a.orbit, 8, x, y)
    scaled = Triangle.from_vertices([(float(np.ldexp(px, k)), float(np.ldexp(py, k))) for px, py in t.vertices])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = locate(scaled, analyze(scaled, 8).orbit, 8, np.ldexp(x, k), np.ldexp(y, k))
    if k >= -900:  # subnormal vertices keep fewer bits: the shape itself is rounded there
        assert np.array_equal(got.labels, base.labels)
    assert got.inside.sum() > 0
