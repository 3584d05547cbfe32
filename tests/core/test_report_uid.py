"""The distinct classes of the fast mesh report (``FastTables.uid``, issue 20 item 1): a class
whose similarity invariant is no other candidate's is distinct without its exact triple; the
invariants are those of the exact class triples, and the numbers equal the exact path's."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from fourtle.core import mesh_fast as F
from fourtle.core.mesh_analysis import analyze_mesh, analyze_mesh_exact
from fourtle.io.mesh_read import from_arrays

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import grid_mesh  # noqa: E402


def _square(area="qa0.004"):
    triangle = pytest.importorskip("triangle")
    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, area)
    return r["vertices"], r["triangles"].astype(np.int64)


def _flat_grid():
    """Class 0 of one shape is class 1 of another, exactly (a flat dyadic grid)."""
    pts, tri = grid_mesh(6, 2, jitter=0.1, seed=0)
    pts = np.round(pts * 64) / 64
    pts[:, 1] *= 0.02
    return pts, tri


def _invariant(t) -> int:
    a, b, c = (int(v) % F._P for v in t)
    return int(F.similarity_invariant(*(np.array([v], dtype=np.int64) for v in (a, b, c)))[0])


@pytest.mark.parametrize("make", [_square, _flat_grid])
def test_class_hashes_are_the_invariants_of_the_exact_class_triples(make):
    t = analyze_mesh(from_arrays(*make()))._t
    cl = np.arange(len(t.shape))
    h = t._class_hashes(cl)
    trips = t._class_triples(cl)
    known = np.flatnonzero(h >= 0)
    assert len(known) > 0.3 * len(cl)
    assert (h[t.j[cl] >= 2] == -1).all()
    assert [int(v) for v in h[known]] == [_invariant(trips[k]) for k in known.tolist()]


@pytest.mark.parametrize("make, drops", [(_square, True), (_flat_grid, False)])
def test_uid_as_the_exact_paths_with_the_hash_filter_dropping_candidates(make, drops, monkeypatch):
    pts, tri = make()
    monkeypatch.setattr(F, "_FEW_CLASSES", 0)  # (the filters, also for a few candidates)
    fast = analyze_mesh(from_arrays(pts, tri))._t
    seen = []
    real = F.FastTables._may_be_similar

    def spy(self, cl, run):
        keep = real(self, cl, run)
        seen.append((len(cl), int(keep.sum())))
        return keep

    monkeypatch.setattr(F.FastTables, "_may_be_similar", spy)
    del fast.__dict__["_uid"]  # (made by the report: made again)
    u = fast.uid
    assert seen and (seen[0][1] < seen[0][0]) == drops  # candidates, some dropped (the square's)
    ref = analyze_mesh_exact(from_arrays(pts, tri))._t
    assert np.array_equal(u, ref.uid)


def test_a_class_of_unknown_invariant_keeps_its_run_compared(monkeypatch):
    """With every invariant unknown the filter keeps every candidate, and the numbers are the same."""
    pts, tri = _flat_grid()
    ref = analyze_mesh_exact(from_arrays(pts, tri))._t.uid
    monkeypatch.setattr(F, "_FEW_CLASSES", 0)
    monkeypatch.setattr(F.FastTables, "_class_hashes", lambda self, cl: np.full(len(cl), -1, dtype=np.int64))
    t = analyze_mesh(from_arrays(pts, tri))._t
    cl = np.arange(len(t.shape))
    assert t._may_be_similar(cl, np.zeros(len(cl), dtype=np.int64)).all()
    assert np.array_equal(t.uid, ref)
