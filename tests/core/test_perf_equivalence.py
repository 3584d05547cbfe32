"""What is cached or computed on demand for speed equals what the straightforward code computes.

For several orbits (the paper's triangles, right, acute, needles up to K ≈ 1 000, a strip that
turns): the mesh's child roles, the orbit's classes, the strip's runs, the rows of Table 2 read
one at a time, the apexes of a few classes, and the drag sample of class indices.
"""

from __future__ import annotations

import numpy as np
import pytest

from fourtle import Triangle, analyze, preset, refine
from fourtle.core import exact
from fourtle.core.analysis import sample_indices
from fourtle.core.mesh import child_roles
from fourtle.core.orbit import TriangleClass, compute_orbit, orbit_triples
from fourtle.core.raster import locate
from fourtle.core.sequence import sequence_rows
from fourtle.core.shape_space import apex_points, log_apex_points
from fourtle.core.strip import _run, strip_construction

SHAPES = {
    "T1": lambda: preset("T1"), "T2": lambda: preset("T2"), "T4": lambda: preset("T4"),
    "right": lambda: Triangle.from_vertices([(0, 0), (1, 0), (0, 1)]),
    "acute": lambda: Triangle.from_vertices([(0, 0), (1, 0), (0.45, 0.7)]),
    "turning": lambda: Triangle.from_vertices([(0, 0), (1, 0), (0.3, 1e-4)]),
    "needle": lambda: preset("needle"),
    "K1000": lambda: Triangle.from_vertices([(0, 0), (1, 0), (1 / 2000, 1 / 2000)]),
}


@pytest.fixture(params=list(SHAPES), scope="module")
def tri(request):
    return SHAPES[request.param]()


def _fresh(t, level=6):
    return analyze(t, level)


def reference_child_roles(orbit):
    """The rule as first written: every class, no cache."""
    ra = np.empty((orbit.K, 3), np.intp)
    rb = np.empty((orbit.K, 3), np.intp)
    for j, (a, b, c) in enumerate(orbit.triples):
        m = 2 * b + 2 * c - a
        ra[j] = exact.roles(m, b, c)
        rb[j] = exact.roles(m, c, b)
    return ra, rb


def test_child_roles_prefixes_and_cache_equal_the_full_rule(tri):
    orbit = compute_orbit(tri.squared_edges)
    ra, rb = reference_child_roles(orbit)
    # grown in pieces, then asked again and in full: always the reference's rows
    for count in (0, 1, 3, 2, 9, orbit.K + 5, None):
        got_a, got_b = child_roles(orbit, count)
        n = orbit.K if count is None else min(count, orbit.K)
        assert got_a.shape == (n, 3) and np.array_equal(got_a, ra[:n]) and np.array_equal(got_b, rb[:n])
    got_a[:] = -1  # the caller's copy: the cache is untouched
    assert np.array_equal(child_roles(orbit)[0], ra)


def test_refine_and_raster_with_prefix_roles_equal_the_full_rule(tri, monkeypatch):
    import fourtle.core.mesh as mesh_mod
    import fourtle.core.raster as raster_mod

    level = 5
    fast = refine(tri, level)
    pts = fast.points[fast.faces].mean(axis=1)
    fast_loc = locate(tri, compute_orbit(tri.squared_edges), 7, pts[:, 0], pts[:, 1])
    full = lambda orbit, count=None: reference_child_roles(orbit)  # noqa: E731
    monkeypatch.setattr(mesh_mod, "child_roles", full)
    monkeypatch.setattr(raster_mod, "child_roles", full)
    slow = refine(tri, level)
    slow_loc = locate(tri, compute_orbit(tri.squared_edges), 7, pts[:, 0], pts[:, 1])
    for f in ("points", "faces", "labels"):
        assert np.array_equal(getattr(fast, f), getattr(slow, f))
    assert np.array_equal(fast_loc.labels, slow_loc.labels) and np.array_equal(fast_loc.ids, slow_loc.ids)


def test_orbit_classes_equal_dataclass_construction(tri):
    orbit = compute_orbit(tri.squared_edges)
    seq, start = orbit_triples(tri.squared_edges)
    assert orbit.classes == tuple(TriangleClass(i, t) for i, t in enumerate(seq))
    assert [c.angles for c in orbit.classes] == [TriangleClass(i, t).angles for i, t in enumerate(seq)]
    assert orbit.triples == list(seq) and orbit.triples is not orbit.triples  # a fresh list each time
    assert orbit.first_nonobtuse == next(i for i, t in enumerate(seq) if not exact.is_obtuse(t))
    assert orbit.cycle_start == start
    again = compute_orbit(tri.squared_edges)
    child_roles(orbit)  # a filled cache changes neither equality nor hash
    assert orbit == again and hash(orbit.classes) == hash(again.classes)


def reference_runs(orbit, n=2000):
    triples = orbit.triples[:n]
    run_of = [0]
    for k in range(1, len(triples)):
        run_of.append(run_of[-1] + (1 if k >= 2 and triples[k - 1][2] != triples[k - 2][2] else 0))
    strip = strip_construction(orbit, n)
    out = []
    for r in range(run_of[-1] + 1):
        members = [k for k in range(len(triples)) if run_of[k] == r]
        first = members[0] if r == 0 else members[0] - 1
        out.append(_run(first, members[-1], triples[first], strip.triangles[first].vertices))
    return tuple(out)


def test_strip_runs_and_prefix_equal_the_straightforward_ones(tri):
    orbit = compute_orbit(tri.squared_edges)
    strip = strip_construction(orbit)
    assert strip.runs == reference_runs(orbit)
    a = _fresh(tri)
    for n in (1, 2, 7, 200):
        pre = a.strip_prefix(n)
        m = min(n, orbit.K)
        assert pre.triangles == strip.triangles[:m]
        assert pre.runs == reference_runs(orbit, m)


def test_lazy_rows_equal_table2(tri):
    a = _fresh(tri)
    rows = a.rows
    K = a.K
    picks = sorted({0, 1, K // 2, K - 2, K - 1} & set(range(K)))
    got = [rows[n] for n in reversed(picks)]  # read out of order, before the whole table exists
    assert "sequence" not in a.__dict__
    full = sequence_rows(a.orbit)
    assert got == [full[n] for n in reversed(picks)]
    assert len(rows) == K and rows[-1] == full[-1] and rows[1:4] == full[1:4]
    assert tuple(rows) == full == a.sequence
    with pytest.raises(IndexError):
        rows[K]


def test_apexes_on_demand_equal_the_whole(tri):
    a = _fresh(tri)
    idx = a.sample(50, keep=[a.K - 1])
    part, logs = a.apexes_at(idx), a.log_apexes_at(idx)  # before the whole is computed
    whole = apex_points(a.orbit)
    assert np.array_equal(a.apexes, whole)
    assert np.array_equal(part, whole[idx])
    assert np.array_equal(a.apexes_at(idx), whole[idx])  # and after
    assert np.array_equal(logs, log_apex_points(a.orbit)[idx])
    assert np.array_equal(a.log_apexes_at(range(a.K)), log_apex_points(a.orbit))


@pytest.mark.parametrize("K,start,limit", [(15, 13, 400), (400, 398, 400), (1001, 999, 400),
                                           (20001, 19999, 400), (20001, 19999, 50), (5000, 4999, 400)])
def test_sample_keeps_the_first_classes_the_cycle_and_what_is_asked(K, start, limit):
    s = sample_indices(K, start, limit, keep=[K // 3, -1, K + 4])
    assert np.all(np.diff(s) > 0) and s[0] == 0 and s[-1] == K - 1
    assert set(range(start, K)) <= set(s.tolist()) and K // 3 in s
    if K <= limit:
        assert s.tolist() == list(range(K))
    else:
        assert len(s) <= limit + 1 and set(range(limit // 8)) <= set(s.tolist())
