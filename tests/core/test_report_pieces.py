"""The pieces the fast mesh report (issue 20 item 1) is made of, each against the plain numpy
way it replaced: the value order of the close runs, the batch modular inverse, the duplicate-point
check, the join of sorted numbers, and no ``numpy.ma`` on the report's path."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as F
from fourtle.core.errors import MeshError
from fourtle.io.mesh_read import _duplicate_points, from_arrays


def test_value_order_sorts_the_values_ties_and_near_ties():
    rng = np.random.default_rng(3)
    n = 20_000
    r = rng.random(n) + 1
    k = rng.integers(0, n, 6000)
    r[k[:3000]] = r[k[3000:]]  # ties
    r[k[:1000]] = r[k[1000:2000]] * (1 + 2.0**-50)  # near ties (share the high bits)
    o = F._value_order(r)
    assert np.array_equal(np.sort(o), np.arange(n))
    assert np.array_equal(r[o], np.sort(r))
    for bad in (np.r_[r, 0.0], np.r_[r, np.inf], np.r_[r, np.nan]):  # not positive finite: argsort
        assert np.array_equal(bad[F._value_order(bad)], bad[np.argsort(bad)], equal_nan=True)


def test_close_runs_as_with_a_stable_argsort():
    rng = np.random.default_rng(4)
    r = rng.random(10_000) + 1
    r[::7] = r[1::7][: len(r[::7])] * (1 + 2.0**-42)
    o = np.argsort(r, kind="stable")
    rs = r[o]
    close = (rs[1:] - rs[:-1]) <= 4 * F._TOL_R * rs[1:]
    want = np.zeros(len(r), dtype=bool)
    want[o[1:][close]] = want[o[:-1][close]] = True
    run = np.empty(len(r), dtype=np.int64)
    run[o] = np.concatenate([[0], np.cumsum(~close)])
    got, got_run = F._close_runs(r, runs=True)
    assert got.sum() > 1000
    assert np.array_equal(got, want) and np.array_equal(got_run, run)


def test_batch_inverse_equals_the_power():
    rng = np.random.default_rng(5)
    for n in (0, 1, 2, 3, 7, 1001):
        x = rng.integers(0, F._P, n)
        if n > 2:
            x[1] = 0
        assert np.array_equal(F._invmod_batch(x), F._invmod(x))


def _lexsort_pair(pts):
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    sp = pts[order]
    same = (sp[1:] == sp[:-1]).all(axis=1)
    if not same.any():
        return None
    k = int(np.argmax(same))
    return tuple(sorted((int(order[k]), int(order[k + 1]))))


def test_duplicate_points_the_pair_the_lexsort_found():
    rng = np.random.default_rng(6)
    p = rng.random((5000, 2))
    assert _duplicate_points(p) is None
    g = np.stack(np.meshgrid(np.arange(30.0), np.arange(30.0)), -1).reshape(-1, 2)  # many equal x, y
    assert _duplicate_points(g) is None
    p[100] = p[4000]
    p[9] = p[3]
    p[3, 0], p[9, 0] = -0.0, 0.0  # equal as floats
    p[50] = p[9]
    assert _duplicate_points(p) == _lexsort_pair(p) == (3, 9)
    g[20] = g[2]
    assert _duplicate_points(g) == _lexsort_pair(g) == (2, 20)


def test_duplicate_points_said_by_from_arrays():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(MeshError, match="Points 1 and 3 are duplicates"):
        from_arrays(pts, [[0, 1, 2], [1, 3, 2]])


def test_join_of_sorted_numbers_by_digit_count():
    sep = ",\n    "
    rng = np.random.default_rng(7)
    for v in (np.sort(rng.choice(10**6, 3000, replace=False)), np.array([0, 1, 9, 10, 99, 100, 999, 1000, 10**17]),
              np.array([0, 0, 5]), np.array([42]), np.arange(1200),
              np.array([7, 2**32 - 1, 2**32, 10**12 + 5, 10**18 - 1]), np.array([10**9, 10**10])):
        assert MA._join_sorted_ints(v, sep) == MA._join_ints(v, sep) == sep.join(map(str, v.tolist()))


def test_the_report_path_imports_no_numpy_ma(tmp_path):
    code = (
        "import sys, numpy as np\n"
        "from fourtle.io.mesh_read import from_arrays\n"
        "from fourtle.core.mesh_analysis import analyze_mesh\n"
        "g = np.stack(np.meshgrid(np.linspace(0, 1, 12), np.linspace(0, 1, 9)), -1).reshape(-1, 2)\n"
        "g = g + np.random.default_rng(1).random(g.shape) * 0.01\n"
        "t = [[i * 12 + j, i * 12 + j + 1, i * 12 + j + 13] for i in range(8) for j in range(11)]\n"
        "t += [[i * 12 + j, i * 12 + j + 13, i * 12 + j + 12] for i in range(8) for j in range(11)]\n"
        "s = analyze_mesh(from_arrays(g, t), 0).to_json()\n"
        "print(len(s), 'numpy.ma' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert int(out[0]) > 100 and out[1] == "False"


def test_k_distribution_by_bincount():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.3, 0.9], [1.2, 1.1], [0.1, 2.0]])
    r = MA.analyze_mesh(from_arrays(pts, [[0, 1, 2], [1, 3, 2], [2, 3, 4]]), 0)
    d = json.loads(r.to_json())
    assert d["K_distribution"] == json.loads(MA.analyze_mesh_exact(from_arrays(pts, [[0, 1, 2], [1, 3, 2],
                                                                                      [2, 3, 4]]), 0).to_json())["K_distribution"]
    assert sum(d["K_distribution"].values()) == 3


def _bins_searchsorted(deg, err, edges):
    e = np.asarray(edges, dtype=np.float64)
    j = np.searchsorted(e, deg, side="right") - 1
    lo, hi = e[np.clip(j, 0, len(e) - 1)], e[np.clip(j + 1, 0, len(e) - 1)]
    with np.errstate(invalid="ignore"):
        ok = (err < F._ANGLE_ERR) & (np.abs(deg - lo) > F._ANGLE_MARGIN) & (np.abs(deg - hi) > F._ANGLE_MARGIN)
    return np.clip(j, 0, len(e) - 2), ok


@pytest.mark.parametrize("edges", [MA.SMALLEST_BINS, MA.LARGEST_BINS, (0, 7, 20, 60), (0.5, 1.5, 2.5, 3.5)])
def test_bins_of_equal_steps_by_a_floor_as_by_searchsorted(edges):
    rng = np.random.default_rng(8)
    e = np.asarray(edges, dtype=np.float64)
    near = np.concatenate([e + d for d in (0.0, 1e-15, -1e-15, 1e-13, -1e-13, 2e-6, -2e-6, 5e-7, -5e-7)])
    deg = np.concatenate([rng.random(5000) * 200 - 10, near, np.nextafter(e, np.inf), np.nextafter(e, -np.inf),
                          [np.nan, -1.0, 190.0, 1e300]])
    err = np.where(rng.random(len(deg)) < 0.05, 1e-3, 1e-12)
    j, ok = F._bins_sure(deg, err, edges)
    j0, ok0 = _bins_searchsorted(deg, err, edges)
    assert np.array_equal(ok, ok0) and ok.sum() > 4000
    assert np.array_equal(j[ok], j0[ok0])
    # just past the margin (within 1e-12 steps of it), huge and infinite values: proven only where the
    # edge-by-edge test proves them, in the same bin
    step = float(e[1] - e[0])
    band = np.concatenate([e + s * (F._ANGLE_MARGIN + f * step * 1e-12) for s in (1, -1) for f in (0.1, 0.5, 1.0, 3.0)])
    deg = np.concatenate([band, [np.inf, -np.inf, 1e300, -1e300, np.nan]])
    err = np.full(len(deg), 1e-12)
    j, ok = F._bins_sure(deg, err, edges)
    j0, ok0 = _bins_searchsorted(deg, err, edges)
    assert not (ok & ~ok0).any() and np.array_equal(j[ok], j0[ok])


def test_active_records_at_level_0_and_past_every_record_as_by_reduceat():
    pts, tri = _grid_for_levels()
    r = MA.analyze_mesh(from_arrays(pts, tri))
    t = r._t
    top = int(t.rec_j.max())
    assert top >= 1  # (orbits with records past class 0)
    for m in (0, 1, top - 1, top, top + 3):
        idx = np.where(t.rec_j <= m, np.arange(len(t.rec_j)), -1)
        assert np.array_equal(r._active_records(m), t.rec_cls[np.maximum.reduceat(idx, t.rec_off[:-1])]), m


def _grid_for_levels():
    rng = np.random.default_rng(6)
    pts = rng.random((120, 2))
    pts[:, 1] *= 0.05  # flat elements: long obtuse runs
    from scipy.spatial import Delaunay

    return pts, Delaunay(pts).simplices.astype(np.int64)


def test_read_triangles_not_copied_unless_read_only():
    pts = np.array([[0, 0], [1, 0], [0, 1], [1, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]], dtype=np.int64)
    assert from_arrays(pts, tri).triangles is not tri  # the caller's array: copied
    assert from_arrays(pts, tri, _own=True).triangles is tri  # read from a file: kept
    tri.flags.writeable = False
    m = from_arrays(pts, tri, _own=True)
    assert m.triangles is not tri and m.triangles.flags.writeable
    with pytest.raises(MeshError, match="Element 1 refers to point 7"):
        from_arrays(pts, [[0, 1, 2], [1, 7, 2]])
    with pytest.raises(MeshError, match="Point 3 has a coordinate that is not a finite number"):
        from_arrays(np.r_[pts[:3], [[np.nan, 1]]], tri)


def test_kept_heap_around_a_large_report_sets_and_restores_glibc(monkeypatch):
    """From HEAP_KEPT_ELEMENTS on, a report (made and written) runs with glibc's ``mmap`` off and the
    heap never trimmed (-1: a finite threshold is at most 2 GiB, which a 10 M-element report's heap
    passes), and after it ``mmap`` again and the memory given back (trim threshold 64 MiB, trimmed);
    FOURTLE_HEAP_TRIM=0 keeps it for the next large mesh (no trim; the uniform refinement's 64 MiB
    threshold not set over it).  Nested: set by the first in, restored by the last out."""
    calls = []
    fake = (lambda p, v: calls.append((p, v)) or 1, lambda pad: calls.append(("trim", pad)) or 1)
    monkeypatch.setattr(F, "_MALLOPT", [fake])
    monkeypatch.setattr(F, "_HEAP_SET", [])
    monkeypatch.setattr(F, "HEAP_KEPT_ELEMENTS", 2)
    monkeypatch.delenv("FOURTLE_HEAP_TRIM", raising=False)
    pts = np.array([[0, 0], [1, 0], [0, 1], [1, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    on = [(F._M_MMAP_MAX, 0), (F._M_TRIM_THRESHOLD, -1)]
    off = [(F._M_MMAP_MAX, 65536), (F._M_MMAP_THRESHOLD, 32 << 20)]
    given = [(F._M_TRIM_THRESHOLD, 64 << 20), ("trim", 0)]
    report = MA.analyze_mesh(from_arrays(pts, tri))
    assert calls == on + off + given
    calls.clear()
    with F.kept_heap(5):  # the uniform refinement's first call inside one: the trim threshold left to it
        F.keep_freed_memory()
    assert calls == on + [(F._M_MMAP_THRESHOLD, 32 << 20)] + off + given
    monkeypatch.setattr(F, "_HEAP_SET", [])
    monkeypatch.setenv("FOURTLE_HEAP_TRIM", "0")  # kept for the next large mesh
    calls.clear()
    report = MA.analyze_mesh(from_arrays(pts, tri))
    assert calls == on + off
    calls.clear()
    text = report.to_json()  # (its level's counts are made here: in the kept heap too)
    assert calls == on + off
    F.keep_freed_memory()  # (the uniform refinement's first call: would trim above 64 MiB)
    assert calls == on + off
    calls.clear()
    with F.kept_heap(5):
        with F.kept_heap(3):
            assert calls == on
        assert calls == on
    assert calls == on + off
    monkeypatch.delenv("FOURTLE_HEAP_TRIM")
    calls.clear()
    assert MA.analyze_mesh(from_arrays(pts, tri)).to_json() == text
    assert calls == 2 * (on + off + given)
    calls.clear()
    with F.kept_heap(1):  # a small mesh: nothing set
        pass
    assert calls == []
    monkeypatch.setattr(F, "_MALLOPT", [])
    assert text == MA.analyze_mesh(from_arrays(pts, tri)).to_json()  # (the real one, if any: the same report)
    monkeypatch.setenv("FOURTLE_KEEP_HEAP", "0")
    monkeypatch.setattr(F, "_MALLOPT", [])
    assert F._mallopt() is None


def test_the_callers_points_changed_after_the_checks_change_nothing():
    """``from_arrays`` keeps floats made from the points (for the report and the level-1 pass): a
    caller's array changed afterwards must not reach the mesh, and the mesh's points are read-only."""
    from fourtle.core.mesh_refine import refine_trimesh

    pts = np.array([[0, 0], [4, 0], [4, 1], [0, 3.0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    clean = refine_trimesh(from_arrays(pts.copy(), tri), 1)
    want_json = MA.analyze_mesh(from_arrays(pts.copy(), tri)).to_json()
    m, m2 = from_arrays(pts, tri), from_arrays(pts, tri)
    pts[2] = [1, 3]  # the caller moves a vertex
    got = refine_trimesh(m, 1)
    assert np.array_equal(got.triangles, clean.triangles) and np.array_equal(got.cls, clean.cls)
    assert np.array_equal(got.points, clean.points)
    assert MA.analyze_mesh(m2).to_json() == want_json
    with pytest.raises(ValueError):
        m.points[0, 0] = 1.0



DERIVED = ("below", "rec_cls", "rec_j", "rec_off", "jmin", "jmax", "jcyc", "degrades", "improves", "P", "groups",
           "cycle", "cid", "L_c", "n_ids", "_wi", "_wc", "W_s", "W_g", "W_below")


@pytest.mark.parametrize("block", [1, 3, 7, 1 << 15])
def test_derive_in_blocks_is_the_whole_derivation(monkeypatch, block):
    """_Tables._derive runs on blocks of DERIVE_BLOCK shapes; on the orbits of a Triangle mesh and
    of a mesh with long orbits and 2-cycles (needles, right angles), for the exact tables and the
    float-decided ones, every attribute equals the derivation of the whole at once
    (tests/core/derive_reference.py) given the same arguments."""
    from derive_reference import derive_whole

    monkeypatch.setattr(MA, "DERIVE_BLOCK", block)
    calls = []
    real = MA._Tables._derive

    def spy(self, *args):
        real(self, *args)
        calls.append((self, args))

    monkeypatch.setattr(MA._Tables, "_derive", spy)
    triangle = pytest.importorskip("triangle")
    sq = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.01")
    needles = (np.array([[0, 0], [1, 0], [0.5, 2.0**-30], [0.5, 1e-4], [0, 1], [0.3, 0.02], [2, 0.5]]),
               np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [1, 5, 0], [1, 6, 4], [0, 5, 3]]))
    for pts, tri in ((sq["vertices"], sq["triangles"].astype(np.int64)), needles):
        MA.analyze_mesh(from_arrays(pts, tri)).to_json()
        MA.analyze_mesh_exact(from_arrays(pts, tri)).to_json()
    assert len(calls) == 4 and sum(isinstance(t, F.FastTables) for t, _ in calls) == 2
    assert max(int(t.K.max()) for t, _ in calls) > 3 and any((t.K - t.cs == 2).any() for t, _ in calls)
    for t, args in calls:
        ref = type("Ref", (), {})()
        for name in ("S", "K", "cs", "off", "shape", "j", "w", "bs", "bg"):
            setattr(ref, name, getattr(t, name))
        derive_whole(ref, *args)
        for name in DERIVED:
            a, b = getattr(t, name), getattr(ref, name)
            if isinstance(a, np.ndarray):
                assert a.dtype == b.dtype and np.array_equal(a, b), name
            else:
                assert a == b, name
