"""The pieces that make the report by chunks cheap (issue 20 item 5): each against the slower way it replaces."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mesh_samples import grid_mesh

from fourtle.core import mesh_chunks as C
from fourtle.core import mesh_fast
from fourtle.core.mesh_analysis import analyze_mesh
from fourtle.io.mesh_read import from_arrays


def triangle_mesh(seed, n_points=60):
    tr = pytest.importorskip("triangle")
    rng = np.random.default_rng(seed)
    pts = np.vstack([[[0, 0], [1, 0], [1, 1], [0, 1]], rng.uniform(0, 1, (n_points, 2))])
    r = tr.triangulate({"vertices": pts})
    return from_arrays(r["vertices"], r["triangles"].astype(np.int64))


def partition(members, runs):
    """The runs as a set of frozensets of members."""
    out: dict = {}
    for m, r in zip(np.asarray(members).tolist(), np.asarray(runs).tolist()):
        out.setdefault(r, set()).add(m)
    return {frozenset(v) for v in out.values()}


@pytest.mark.parametrize("seed", range(6))
def test_close_groups_are_the_close_runs_of_mesh_fast(seed):
    rng = np.random.default_rng(seed)
    base = rng.uniform(0.5, 2.0, 5000 if seed % 2 else 300)
    tol = mesh_fast._TOL_R
    # planted: exact ties, chains of small gaps (one run), pairs just inside and far outside 4·tol
    near = base[:40] * (1 + tol * rng.uniform(0, 3.9, 40))
    chain = base[40] * (1 + 3.5 * tol * np.arange(6))
    far = base[50:60] * (1 + 5 * tol)
    r = rng.permutation(np.concatenate([base, base[:30], near, chain, far]))
    close, run = mesh_fast._close_runs(r, runs=True)
    members, runs = C._close_groups(r)
    assert sorted(members.tolist()) == np.flatnonzero(close).tolist()
    assert (np.diff(runs) >= 0).all() and (np.diff(r[members]) >= 0).all()  # in sorted order, runs together
    assert partition(members, runs) == partition(np.flatnonzero(close), run[close])
    assert len(partition(members, runs)) >= 40  # (the planted runs are there)


def test_renumbering_by_marks_is_np_unique_and_clears_its_marks():
    rng = np.random.default_rng(1)
    ren = C._Renumber()
    for P, T in ((50, 40), (500, 700), (30, 10), (500, 5)):  # (a smaller mesh after a larger: marks reused)
        tri = rng.integers(0, P, (T, 3))
        for a, b in ((0, T), (T // 3, T // 2 + 1), (T - 1, T)):
            used, local = ren(tri[a:b], P)
            u2, inv = np.unique(tri[a:b], return_inverse=True)
            assert used.tolist() == u2.tolist() and local.tolist() == inv.reshape(-1, 3).tolist()
            assert not ren.used.any()


def test_a_checked_chunk_is_what_from_arrays_makes_of_it():
    mesh = triangle_mesh(4, 80)
    floats = mesh.__dict__["_floats"]
    T = mesh.n_elements
    for a, b in ((0, T // 3), (T // 3, T), (5, 6)):
        pts, tri, ids = C._chunk_args(mesh.points, mesh.triangles, mesh.element_ids, a, b)
        ref = from_arrays(pts, tri)
        sub = C.checked_chunk(pts, tri, ids, C._floats_of(floats, a, b))
        for x, y in zip(np.concatenate([*ref.__dict__["_floats"][0], *ref.__dict__["_floats"][1:]]),
                        np.concatenate([*sub.__dict__["_floats"][0], *sub.__dict__["_floats"][1:]])):
            assert x == y  # the sliced floats are the chunk's own, bit for bit
        assert mesh_fast.applies(sub) and sub.points.tolist() == ref.points.tolist()
        ref.element_ids = ids
        assert analyze_mesh(sub, 2).to_json() == analyze_mesh(ref, 2).to_json()
        p1 = C.analyze_chunk(pts, tri, ids, 1, 20.0, C.SMALLEST_BINS, C.LARGEST_BINS, checked=True)
        p2 = C.analyze_chunk(pts, tri, ids, 1, 20.0, C.SMALLEST_BINS, C.LARGEST_BINS)
        assert p1.fr.tolist() == p2.fr.tolist() and p1.degrading_text == p2.degrading_text


def test_the_shared_floats_are_read_only_views():
    mesh = triangle_mesh(2, 30)
    Ls, det, *_ = C._floats_of(mesh.__dict__["_floats"], 3, 9)
    assert len(det) == 6 and np.shares_memory(det, mesh.__dict__["_floats"][1])
    with pytest.raises(ValueError):
        det[0] = 1.0  # (a chunk's report writing into them would change the next chunk's)
    with pytest.raises(ValueError):
        Ls[0][0] = 1.0


def test_the_degrading_list_joined_from_the_chunks_parts_or_made_at_the_end(monkeypatch):
    pts, tri = grid_mesh(8, 6, jitter=0.35, seed=2)
    mesh = from_arrays(pts, tri)
    ref = analyze_mesh(mesh, 1).to_json()
    r = C.analyze_chunked(mesh, 1, chunk_elements=7)
    assert len(r._deg) > 7 and r._deg_text is not None and len(r._deg_text) > 1  # several chunks' parts
    assert r.to_json() == ref
    real = C.partial_of_report

    def no_text(rep):
        p = real(rep)
        p.degrading_text = None
        return p

    monkeypatch.setattr(C, "partial_of_report", no_text)  # a sender without its part: written here
    r = C.analyze_chunked(mesh, 1, chunk_elements=7)
    assert r._deg_text is None and r.to_json() == ref


FORKED_HASHES = """
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from mesh_samples import grid_mesh
from fourtle.core import mesh_chunks as C
from fourtle.io.mesh_read import from_arrays
pts, tri = grid_mesh(5, 4, jitter=0.3, seed=4)  # and a copy turned by 180°: its classes are the first half's
mesh = from_arrays(np.vstack([pts, -pts[1:]]), np.vstack([tri, np.where(tri == 0, 0, tri + len(pts) - 1)]))
calls = []
real = C.class_hashes
C.class_hashes = lambda *a: calls.append(len(a[2])) or real(*a)  # (the forked workers inherit it: their own lists)
C._HASH_SPLIT = 1
r = C.analyze_chunked(mesh, 1, chunk_elements=len(tri), workers=2)
assert r.hashed > 2 and not calls, (r.hashed, calls)  # every hash made in the workers
sys.stdout.write(r.to_json())
"""


def test_the_merge_hashes_are_made_in_the_forked_workers():
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork here")
    pts, tri = grid_mesh(5, 4, jitter=0.3, seed=4)
    ref = analyze_mesh(from_arrays(np.vstack([pts, -pts[1:]]), np.vstack([tri, np.where(tri == 0, 0, tri + len(pts) - 1)])),
                       1).to_json()
    here = str(Path(__file__).resolve().parent)
    out = subprocess.run([sys.executable, "-c", FORKED_HASHES, here], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout == ref


def test_a_local_dask_cluster_takes_the_mesh_from_the_reading_process(monkeypatch):
    # its workers forked from this process when it runs no other thread (then they inherit the mesh, and each
    # chunk is sent as two numbers); here threads of this process stand for them (quick to start in a test)
    pytest.importorskip("dask.distributed")
    monkeypatch.setitem(C.LOCAL_DASK, "processes", False)
    monkeypatch.setattr(C, "_fork_ok", lambda: True)
    monkeypatch.setattr(C, "_HASH_SPLIT", 1)
    sent = []  # what each task was, and its arguments
    real_engine = C.engine

    def engine(*a):
        eng = real_engine(*a)
        submit = eng.submit
        eng.submit = lambda fn, *args, **kw: sent.append((fn.__name__, args)) or submit(fn, *args, **kw)
        return eng

    monkeypatch.setattr(C, "engine", engine)
    pts, tri = grid_mesh(5, 4, jitter=0.3, seed=4)
    mesh = from_arrays(np.vstack([pts, -pts[1:]]), np.vstack([tri, np.where(tri == 0, 0, tri + len(pts) - 1)]))
    ref = analyze_mesh(mesh, 1).to_json()
    mesh = from_arrays(mesh.points, mesh.triangles)
    r = C.analyze_chunked(mesh, 1, chunk_elements=len(tri), workers=2, scheduler="local-dask")
    assert r.to_json() == ref
    assert [a[:2] for fn, a in sent if fn == "analyze_forked_range"] == [(0, len(tri)), (len(tri), 2 * len(tri))]
    assert sum(len(a[0]) for fn, a in sent if fn == "forked_class_hashes") == r.hashed > 2
    assert {fn for fn, _ in sent} == {"analyze_forked_range", "forked_class_hashes"}  # (no arrays of a chunk sent)
    assert not C._FORKED  # (let go)


@pytest.mark.parametrize("workers", [2, 3])
def test_the_close_runs_split_by_key_ranges_are_the_same(monkeypatch, workers):
    rng = np.random.default_rng(workers)
    base = rng.uniform(0.5, 2.0, 20000)
    tol = mesh_fast._TOL_R
    chains = np.concatenate([b * (1 + 3.5 * tol * np.arange(5)) for b in base[:300]])
    r = rng.permutation(np.concatenate([base, base[:200], chains]))
    fc = C._FloatClasses(None, None)
    ref_members, ref_runs = C._close_groups(r)
    monkeypatch.setattr(C, "_SORT_SPLIT", 10)
    eng = C._InProcess()
    eng.workers = workers
    submitted = []
    eng.submit = lambda fn, *a: submitted.append(len(a[0])) or fn(*a)
    fc.engine = eng
    members, runs = fc.close_groups(r)
    assert len(submitted) == workers and max(submitted) < 0.7 * len(r)  # (about equal ranges)
    assert members.tolist() == ref_members.tolist() or sorted(members.tolist()) == sorted(ref_members.tolist())
    assert (np.diff(r[members]) >= 0).all() and (np.diff(runs) >= 0).all()
    assert partition(members, runs) == partition(ref_members, ref_runs)
    crowded = np.full(5000, 1.25) * (1 + tol * rng.uniform(0, 1, 5000))  # one run: no cut, in one piece
    submitted.clear()
    members, runs = fc.close_groups(crowded)
    assert not submitted and partition(members, runs) == {frozenset(range(5000))}


def test_each_thread_renumbers_with_its_own_marks():
    import threading

    seen = []
    t = threading.Thread(target=lambda: seen.append(C._per_thread.renumber))
    t.start()
    t.join()
    assert seen[0] is not C._per_thread.renumber  # (two reports at once in two threads: no shared marks)
    used, local = C._renumber(np.array([[5, 2, 9]]), 10)
    assert used.tolist() == [2, 5, 9] and local.tolist() == [[1, 0, 2]]
