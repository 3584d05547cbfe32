"""The float-decided mesh report (core/mesh_fast.py, issue 20 item 1) equals the exact one
(:func:`analyze_mesh_exact`, the object-array path it replaced) field by field, floats bit for bit,
on Triangle and gmsh meshes and on the cases where floats cannot decide: exact ties, right
angles, angles on a bin edge or on the threshold, near-collinear needles, huge and tiny
coordinates, many similar elements and elements similar to the last bit."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fourtle.core import mesh_fast
from fourtle.core.errors import MeshError
from fourtle.core.mesh_analysis import PER_ELEMENT, analyze_mesh, analyze_mesh_exact, element_triples
from fourtle.io.mesh_read import from_arrays, read_mesh

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import grid_mesh  # noqa: E402

MESHES = Path(__file__).resolve().parents[2] / "src" / "fourtle" / "resources" / "meshes"


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64).tolist()


def same(points, tri, level=0, **kw):
    """The fast report of ``from_arrays(points, tri)`` equals the exact one; returns it."""
    fast = analyze_mesh(from_arrays(points, tri), level, **kw)
    assert isinstance(fast._t, mesh_fast.FastTables)
    text = fast.to_json()  # first: what the JSON needs, before anything exact is made
    assert "_exact_tables" not in fast._t.__dict__  # … needed no exact table
    ref = analyze_mesh_exact(from_arrays(points, tri), level, **kw)
    assert text == ref.to_json()
    assert json.loads(text) == ref.as_dict()
    assert np.array_equal(fast.element_shape, ref.element_shape)
    assert np.array_equal(fast._t.shape, ref._t.shape) and np.array_equal(fast._t.j, ref._t.j)  # (per class)
    assert fast.multiplicity == ref.multiplicity
    assert fast.distinct_shapes_ever == ref.distinct_shapes_ever
    for m in (0, 1, 4):
        a, b = fast.stats_at(m), ref.stats_at(m)
        assert a.classes_at_level == b.classes_at_level
        assert (a.smallest_angle_deg, a.worst_where, a.histogram, a.histogram_largest, a.fraction_below) == \
            (b.smallest_angle_deg, b.worst_where, b.histogram, b.histogram_largest, b.fraction_below)
        assert _bits([a.mean_smallest_deg]) == _bits([b.mean_smallest_deg])
        assert _bits(fast.smallest_at_level(m)) == _bits(ref.smallest_at_level(m))
    s1, s2 = fast.level_series([0, 2, 7]), ref.level_series([0, 2, 7])
    assert _bits(s1["worst"]) == _bits(s2["worst"]) and _bits(s1["mean"]) == _bits(s2["mean"])
    assert s1["worst_where"] == s2["worst_where"]
    for name in PER_ELEMENT:
        assert _bits(fast.per_element(name)) == _bits(ref.per_element(name)), name
    assert fast.shapes == ref.shapes
    assert [fast.shape_info[i] for i in range(len(ref.shapes))] == list(ref.shape_info)
    assert [tuple(o.triples) for o in fast.orbits] == [tuple(o.triples) for o in ref.orbits]
    assert fast.class_counts == ref.class_counts and fast.limit_shares == ref.limit_shares
    for table in ("elements", "shapes", "histogram"):
        assert fast.csv(table) == ref.csv(table)
    assert fast.to_json() == text  # the same after the exact parts were made
    return fast


def n_fast(report) -> int:
    """How many shapes the floats decided."""
    return report._t.n_float_shapes


def triangle_mesh(seed, n=400, opts="q", scale=None):
    triangle = pytest.importorskip("triangle")
    rng = np.random.default_rng(seed)
    s = 10.0 ** (rng.integers(-8, 8) if scale is None else scale)
    pts = rng.uniform(-1, 1, (n, 2)) * s + rng.uniform(-1, 1, 2) * s * 10
    r = triangle.triangulate({"vertices": pts}, opts)
    return r["vertices"], r["triangles"].astype(np.int64)


@pytest.mark.parametrize("seed", range(5))
def test_random_triangle_meshes(seed):
    pts, tri = triangle_mesh(seed, opts=("q", "qa0.01", "", "q30", "q")[seed])
    r = same(pts, tri, level=seed % 3)
    assert n_fast(r) > len(r.shapes) // 2  # most shapes decided by the floats


def test_unit_square_quality_mesh_like_the_benchmark():
    """Triangle's mesh of the unit square (the benchmark's): isosceles elements by the thousand
    and elements similar to the last bit of their coordinates."""
    triangle = pytest.importorskip("triangle")
    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.002")
    rep = same(r["vertices"], r["triangles"].astype(np.int64), level=2)
    assert n_fast(rep) > 0.8 * len(rep.shapes)


def test_shipped_and_gmsh_meshes(tmp_path):
    from mesh_samples import gmsh_square_with_hole

    for name in sorted(p.name for p in MESHES.glob("*.msh"))[:3]:
        m = read_mesh(MESHES / name)
        same(m.points, m.triangles, level=1)
    m = read_mesh(gmsh_square_with_hole(tmp_path / "h.msh", size=0.08))
    same(m.points, m.triangles, level=3)


def test_structured_grids_many_equal_shapes():
    for jitter in (0.0, 0.25):
        pts, tri = grid_mesh(10, 7, jitter=jitter, seed=2)
        same(pts, tri, level=1)
        same(pts * 2.0**40 + 3, tri)


def test_right_angles_ties_bin_edges_and_the_threshold():
    h = math.sqrt(3) / 2
    t20 = math.tan(math.radians(20))
    pts = np.array([[0, 0], [1, 0], [0, 1], [0.5, h], [0.5, 0.5], [0.5, 0.5 + 2.0**-45], [2, 0], [0.5, 0.5 * t20],
                    [0.3, 0.8], [1, 1], [0.5, 0.1]], dtype=float)
    tri = np.array([[0, 1, 2],  # right isosceles: a right angle exactly, 45° on a bin edge
                    [0, 1, 3],  # equilateral: 60° on a bin edge
                    [0, 1, 4],  # right angle at the apex
                    [0, 1, 5],  # a hair off it
                    [0, 6, 2],  # right, not isosceles
                    [0, 1, 7],  # smallest angle at the threshold (20° as near as floats get)
                    [0, 1, 8], [1, 9, 2], [0, 1, 10]], dtype=np.int64)
    same(pts, tri, level=2)
    same(pts, tri, level=1, threshold_deg=45.0)
    same(pts, tri, level=0, threshold_deg=60.0, bins=(0, 20, 45, 60), bins_largest=(60, 90, 120, 180))


def test_needles_huge_tiny_and_obtuse_runs():
    e = 2.0**-52
    pts = np.array([[0, 0], [1, 0], [0.5, e], [0.5, 1e-9], [1e-300, 2e-300], [3e-300, 1e-300],
                    [1e300, 0], [0, 1e300], [1e300, 1e300], [0.3, 1e-3], [2, 1e-4]], dtype=float)
    tri = np.array([[0, 1, 2],  # a needle one ulp high: a long obtuse run, exact
                    [0, 1, 3],  # a needle, long run
                    [0, 4, 5],  # tiny (below the float filters' range)
                    [0, 6, 7], [6, 8, 7],  # huge
                    [0, 1, 9],  # obtuse, a few steps
                    [1, 10, 9]], dtype=np.int64)
    same(pts, tri, level=3)


def test_similar_elements_at_different_scales_and_places():
    """Exactly similar elements far apart and of very different sizes are one shape; elements
    similar but for the last bit are two."""
    base = np.array([[0.5, 0.5], [1.5, 0.5], [0.75, 1.125]])  # dyadic: scaled and moved exactly
    pts, tri = [], []
    for k, (s, off) in enumerate([(1, 0), (2.0**-20, 5), (2.0**30, -7), (0.75, 1024)]):
        pts.append(base * s + off)
        tri.append(np.arange(3) + 3 * k)
    q = base.copy()
    q[2, 1] = np.nextafter(q[2, 1], 1)
    pts.append(-q)
    tri.append(np.arange(3) + 3 * len(tri))
    r = same(np.concatenate(pts), np.array(tri), level=1)
    assert len(r.shapes) == 2 and r.multiplicity == [4, 1]


def test_degenerate_elements_are_said_as_before():
    pts = np.array([[0, 0], [1, 0], [2, 0], [0, 1]], dtype=float)
    with pytest.raises(MeshError, match="Element 0 is degenerate: its vertices are collinear"):
        from_arrays(pts, [[0, 1, 2], [0, 1, 3]])
    m = from_arrays(pts, [[0, 1, 2], [0, 1, 3], [1, 1, 3]], skip_degenerate=True)
    assert [e for e, _ in m.skipped] == [0, 2]
    assert m.triples == element_triples(pts, [[0, 1, 3]])[0]
    same(pts[[0, 1, 3]], [[0, 1, 2]])


def test_triples_made_when_first_read_and_exact_path_for_given_triples():
    pts, tri = triangle_mesh(3, n=60)
    m = from_arrays(pts, tri)
    assert m.__dict__["_triples"] is mesh_fast._LAZY
    assert m.triples == element_triples(pts, tri)[0]
    assert mesh_fast.applies(m)
    m.triples = list(m.triples)  # set by hand: the exact path
    assert not mesh_fast.applies(m)
    assert not isinstance(analyze_mesh(m)._t, mesh_fast.FastTables)


def test_equal_classes_of_two_orbits_found_where_one_float_key_is_loose():
    """A flat dyadic grid: class 0 of one shape is class 1 of another, exactly, and only one of
    the two has a tight float key (the other's comes from the integers)."""
    pts, tri = grid_mesh(6, 2, jitter=0.1, seed=0)
    pts = np.round(pts * 64) / 64
    pts[:, 1] *= 0.02
    r = same(pts, tri)
    assert r.distinct_shapes_ever == 68


def test_a_mesh_sent_to_another_process_keeps_its_lazy_triples():
    import copy
    import pickle

    pts, tri = triangle_mesh(1, n=40)
    m = from_arrays(pts, tri)
    for m2 in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m)):
        assert m2.__dict__["_triples"] is mesh_fast._LAZY and mesh_fast.applies(m2)
        assert m2.triples == element_triples(pts, tri)[0]
        assert analyze_mesh(m2).to_json() == analyze_mesh_exact(from_arrays(pts, tri)).to_json()


def test_shape_hash_equal_for_similar_elements_and_apart_for_others():
    """The modular invariant of the exact squared edges: equal for similar elements (any order of
    vertices, any place and power-of-two scale), different for the near copies of a Triangle mesh."""
    base = np.array([[0.5, 0.5], [1.5, 0.5], [0.75, 1.125]])
    pts = np.concatenate([base, base[[2, 0, 1]] * 2.0**-30 + 8, -base * 2.0**12])
    tri = np.arange(9).reshape(3, 3)
    h = mesh_fast.shape_hash(pts, tri)
    assert h[0] == h[1] == h[2] and h[0] >= 0
    triangle = pytest.importorskip("triangle")
    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.002")
    p, t = r["vertices"], r["triangles"].astype(np.int64)
    hs = mesh_fast.shape_hash(p, t)
    trips = element_triples(p, t)[0]
    assert len(set(hs.tolist())) == len(set(trips))  # no two shapes share a value here


def test_join_ints_is_the_join_of_str():
    from fourtle.core.mesh_analysis import _join_ints

    rng = np.random.default_rng(4)
    for v in ([0], [7, 0, 10, 99, 100, 999, 1000, 1001, 123456789], rng.integers(0, 10**17, 500),
              np.sort(rng.choice(10**6, 5000, replace=False)), [10**18 + 3, 2], [-5, 3]):
        v = np.asarray(v, dtype=np.int64)
        assert _join_ints(v, ",\n    ") == ",\n    ".join(map(str, v.tolist()))


def test_meshes_of_no_float_shape_and_of_no_exact_shape():
    """Every shape by the integers (coordinates below the float filters' range), and every shape
    by the floats (one plain acute element)."""
    same(np.array([[0, 0], [1e-300, 0], [0, 1e-300], [1e-300, 1e-300]]), [[0, 1, 2], [1, 3, 2]], level=1)
    r = same(np.array([[0, 0], [1, 0], [0.3, 0.8]]), [[0, 1, 2]], level=2)
    assert n_fast(r) == 1


def test_blocks_of_shapes_give_the_report_of_one_pass(monkeypatch):
    """The float pipeline runs on blocks of shapes (mesh_fast._BLOCK): with blocks of 7 shapes,
    float-decided and exact shapes interleaved across many blocks, the report is still the exact
    one, field by field."""
    seen = []
    real = mesh_fast._float_block

    def spy(a, *rest):
        seen.append(len(a))
        return real(a, *rest)

    monkeypatch.setattr(mesh_fast, "_BLOCK", 7)
    monkeypatch.setattr(mesh_fast, "_float_block", spy)
    triangle = pytest.importorskip("triangle")
    sq = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.01")
    gp, gt = grid_mesh(4, 3, jitter=0.0, seed=0)  # right angles: shapes on the exact integers
    pts = np.concatenate([sq["vertices"], gp + 5.0])
    gt = gt + len(sq["vertices"])
    h = len(gt) // 2
    tri = np.concatenate([gt[:h], sq["triangles"].astype(np.int64), gt[h:]])  # before, among and after
    r = same(pts, tri, level=2)
    assert len(seen) > 10 and max(seen) == 7
    assert 0 < n_fast(r) < len(r.shapes)  # both kinds of shapes, in blocks
    h = math.sqrt(3) / 2
    pts = np.array([[0, 0], [1, 0], [0, 1], [0.5, h], [0.5, 0.5], [0.3, 0.8], [1, 1], [0.5, 0.1], [2, 0.3]])
    tri = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 1, 5], [1, 6, 2], [0, 1, 7], [1, 8, 6], [0, 1, 8]])
    same(pts, tri, level=1)


def test_reports_run_on_small_pages(monkeypatch):
    """numpy's huge-page advice is off while a report runs (mesh_fast.small_pages) and as it was
    after; FOURTLE_HUGE_PAGES=1 keeps it."""
    get = mesh_fast.huge_page_advice
    if get() is None or mesh_fast._madvise_switch() is None:
        pytest.skip("this numpy has no huge-page switch")
    seen = []
    real = mesh_fast._float_block

    def spy(*args):
        seen.append(get())
        return real(*args)

    monkeypatch.setattr(mesh_fast, "_float_block", spy)
    pts, tri = triangle_mesh(1, n=60)
    before = get()
    for setting, expected in ((None, False), ("1", before)):
        if setting is None:
            monkeypatch.delenv("FOURTLE_HUGE_PAGES", raising=False)
        else:
            monkeypatch.setenv("FOURTLE_HUGE_PAGES", setting)
        seen.clear()
        analyze_mesh(from_arrays(pts, tri)).to_json()
        assert seen and set(seen) == {expected}
        assert get() == before
    monkeypatch.delenv("FOURTLE_HUGE_PAGES")
    was = mesh_fast._madvise_switch()(True)
    try:
        with mesh_fast.small_pages():
            assert get() is False
            with mesh_fast.small_pages():
                assert get() is False
            assert get() is False
        assert get() is True
    finally:
        mesh_fast._madvise_switch()(was)


def test_small_pages_in_two_threads_that_overlap():
    """Two threads' small_pages that overlap (A in, B in, A out, B out): the advice stays off until
    the last one is out, and is as it was after both."""
    import threading

    get = mesh_fast.huge_page_advice
    if get() is None or mesh_fast._madvise_switch() is None:
        pytest.skip("this numpy has no huge-page switch")
    was = mesh_fast._madvise_switch()(True)
    steps = [threading.Event() for _ in range(3)]
    seen = []

    def a():
        with mesh_fast.small_pages():
            steps[0].set()  # A is in
            steps[1].wait(10)  # … until B is in
        steps[2].set()  # A is out

    try:
        t = threading.Thread(target=a)
        t.start()
        assert steps[0].wait(10)
        with mesh_fast.small_pages():
            steps[1].set()
            assert steps[2].wait(10)
            seen.append(get())  # B still in, A out
        t.join(10)
        seen.append(get())
    finally:
        steps[1].set()
        mesh_fast._madvise_switch()(was)
    assert seen == [False, True]
