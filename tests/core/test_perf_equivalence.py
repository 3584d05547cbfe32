"""What is cached or computed on demand for speed equals what the straightforward code computes.

For several orbits (the paper's triangles, right, acute, needles up to K ≈ 1 000, a strip that
turns): the mesh's child roles, the orbit's classes, the strip's runs, the rows of Table 2 read
one at a time, the apexes of a few classes, and the drag sample of class indices.
"""

from __future__ import annotations

import math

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


def reference_orbit_triples(t0):
    """The orbit loop as first written: exact.next_class per class, no inlining."""
    seen, seq = {}, []
    t = exact.sort_desc(*t0)
    while t not in seen:
        seen[t] = len(seq)
        seq.append(t)
        t = exact.next_class(t)
    return seq, seen[t]


BIG = {**SHAPES, "K16000": lambda: Triangle.from_vertices([(0, 0), (1, 0), (2**-15, 2**-15)]),
       "tie": lambda: Triangle.from_squared_edges(5, 4, 1)}


@pytest.mark.parametrize("name", list(BIG))
def test_inlined_orbit_loop_equals_next_class(name):
    t0 = BIG[name]().squared_edges
    assert orbit_triples(t0) == reference_orbit_triples(t0)


def test_lazy_classes_behave_as_the_tuple(tri):
    orbit = compute_orbit(tri.squared_edges)
    seq, _ = reference_orbit_triples(tri.squared_edges)
    full = tuple(TriangleClass(i, t) for i, t in enumerate(seq))
    cls = orbit.classes
    assert len(cls) == len(full) and cls[-1] == full[-1] and cls[0] is cls[0]
    assert cls[1:4] == full[1:4] and cls[::-1] == full[::-1] and list(cls) == list(full)
    assert cls == full and full == cls and cls == compute_orbit(tri.squared_edges).classes
    assert hash(cls) == hash(full)
    assert cls != full[:-1] + (TriangleClass(len(full) - 1, (7, 5, 3)),)
    with pytest.raises(IndexError):
        cls[len(full)]


@pytest.mark.parametrize("name", ["needle", "K1000", "K16000", "T1"])
def test_refine_counts_only_the_present_classes(name):
    from fourtle.core.counts import counts_at

    t = BIG[name]()
    orbit = compute_orbit(t.squared_edges)
    for level in (0, 1, 4, 6):
        mesh = refine(t, level, orbit=orbit)
        assert mesh.labels.dtype == np.int32 and mesh.n_faces == 4**level
        assert np.array_equal(np.bincount(mesh.labels, minlength=orbit.K), counts_at(orbit, level))


@pytest.mark.parametrize("name", list(BIG))
def test_bounds_search_the_orbit_as_the_straightforward_loops(name):
    """The indices and exact decisions of bounds.evaluate, found the way first written."""
    from fourtle.core.bounds import evaluate

    orbit = compute_orbit(BIG[name]().squared_edges)
    t, K, N = orbit.triples, orbit.K, orbit.first_nonobtuse
    got = evaluate(orbit)
    s_alpha = [x[0] + x[1] - x[2] for x in t]
    s_beta = [x[0] + x[2] - x[1] for x in t]
    i_max = min(range(K), key=s_alpha.__getitem__)
    i_min = max(range(K), key=s_alpha.__getitem__)
    assert got["alpha_max_lower"].note == f"α_MAX is the smallest angle of t_{i_max}"
    assert got["alpha_min_half"].note == f"α_min is the smallest angle of t_{i_min}"
    fail = next((i for i in range(N) if s_beta[i + 1] >= s_beta[i]), None)
    assert got["beta_increasing"].holds == (fail is None)
    assert got["beta_increasing"].observed == ("increasing" if fail is None else f"β_{fail + 1} ≤ β_{fail}")
    obtuse_idx = [i for i in range(N + 1) if exact.is_obtuse(t[i])]
    c = t[0][2]
    assert got["beta_upper"].holds == all(s_beta[i] >= 2 * c for i in obtuse_idx)
    i_b = min(obtuse_idx, key=s_beta.__getitem__) if obtuse_idx else 0
    assert got["beta_upper"].observed == pytest.approx(math.degrees(orbit.classes[i_b].angles[1]), abs=0)


@pytest.mark.parametrize("name", ["T1", "needle", "K1000", "K16000", "right", "acute"])
def test_counts_table_rows_equal_the_closed_form(name):
    from fourtle.core.counts import counts_at, counts_table

    orbit = compute_orbit(BIG[name]().squared_edges)
    for m, row in enumerate(counts_table(orbit, 12)):
        assert row == counts_at(orbit, m)[: min(m + 1, orbit.K)]


@pytest.mark.parametrize("name", ["T1", "needle", "K1000", "acute", "turning"])
def test_equal_topology_keys_mean_equal_faces_and_affine_points(name):
    from fourtle.core.mesh import grid_coordinates, topology_key

    t = BIG[name]()
    v = np.asarray(t.vertices, float)
    keys = set()
    for level in (0, 3, 6):
        st = grid_coordinates(level)
        base = refine(t, level)
        for f in (1.0, 1.0005, 1.002, 0.999, 1.3):
            moved = Triangle.from_vertices([tuple(v[0]), tuple(v[1]), (v[2, 0] * f, v[2, 1])])
            orbit = compute_orbit(moved.squared_edges)
            m = refine(moved, level, orbit=orbit)
            w = np.asarray(moved.vertices, float)
            affine = w[0] + st[:, :1] * (w[1] - w[0]) + st[:, 1:] * (w[2] - w[0])
            assert np.allclose(m.points, affine, rtol=0, atol=1e-12 * np.abs(w).max())
            key = topology_key(moved, orbit, level)
            keys.add(key)
            if key == topology_key(t, compute_orbit(t.squared_edges), level):
                assert np.array_equal(m.faces, base.faces) and np.array_equal(m.labels, base.labels)
    assert len(keys) >= 3  # the levels differ at least


def test_lazy_bounds_are_the_evaluated_claims():
    from fourtle import Triangle, analyze
    from fourtle.core.bounds import evaluate

    for z in ((0.3, 0.2), (0.5, 0.6), (1 / 2000, 1 / 2000)):
        a = analyze(Triangle.from_vertices([(0, 0), (1, 0), z]), 6)
        assert not a.bounds_evaluated
        b = a.bounds
        assert a.bounds_evaluated and a.bounds is b
        assert {k: v.to_json() for k, v in b.items()} == {k: v.to_json() for k, v in evaluate(a.orbit).items()}


def test_sample_of_nearby_orbits_draws_the_same_middle_classes():
    # a drag changes K by a few classes a frame: the evenly spaced middle of the sample stays put
    a, b = sample_indices(1003, 1001, 150), sample_indices(1009, 1007, 150)
    lo, hi = 150 // 8, 1001 - 150 // 16  # the middle both samples span
    mid_a = set(a[(a >= lo) & (a < hi)].tolist())
    mid_b = set(b[(b >= lo) & (b < hi)].tolist())
    assert len(mid_a) > 40 and mid_a == mid_b
    assert len(np.unique(np.diff(sorted(mid_a)))) == 1  # evenly spaced


def reference_roles(e01, e12, e02):
    """exact.roles as first written: sort the edges, ties by their order e01, e12, e02."""
    edges = [(e01, 0, (0, 1)), (e12, 1, (1, 2)), (e02, 2, (0, 2))]
    edges.sort(key=lambda e: (-e[0], e[1]))
    longest, second = edges[0][2], edges[1][2]
    p = next(v for v in longest if v in second)
    q = longest[0] if longest[1] == p else longest[1]
    return (p, q, 3 - p - q)


def test_roles_are_the_sorted_rule_with_its_ties():
    import itertools
    import random

    rng = random.Random(5)
    cases = list(itertools.product(range(4), repeat=3))  # every tie pattern
    cases += [tuple(rng.choice([rng.randint(1, 5), rng.getrandbits(130)]) for _ in range(3)) for _ in range(5000)]
    for t in cases:
        assert exact.roles(*t) == reference_roles(*t), t
