"""The mesh report by chunks (issue 20 item 5): its JSON is the one-shot report's, character for character,
however the elements are cut into chunks and wherever the chunks run."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mesh_samples import gmsh_square_with_hole, grid_mesh, write

import fourtle
from fourtle.core.errors import InvalidInputError
from fourtle.core import mesh_chunks as C
from fourtle.core.mesh_analysis import MeshReport, analyze_mesh
from fourtle.io.mesh_read import from_arrays, read_mesh
from fourtle.io.samples import SAMPLES, sample_path


def one_shot(mesh, level=0, thr=20.0):
    return analyze_mesh(mesh, level, threshold_deg=thr).to_json()


def chunked(mesh, k, level=0, thr=20.0, **kw):
    r = C.analyze_chunked(mesh, level, threshold_deg=thr, chunk_elements=k, **kw)
    return r.to_json()


@pytest.fixture(scope="module")
def gmsh_file(tmp_path_factory):
    pytest.importorskip("gmsh")
    return gmsh_square_with_hole(tmp_path_factory.mktemp("m") / "sq.msh", 0.25)


def triangle_mesh(seed, n_points=60, square=1.0):
    tr = pytest.importorskip("triangle")
    rng = np.random.default_rng(seed)
    pts = np.vstack([[[0, 0], [1, 0], [1, 1], [0, 1]], rng.uniform(0, 1, (n_points, 2))])
    pts[:, 1] *= square
    r = tr.triangulate({"vertices": pts})
    return from_arrays(r["vertices"], r["triangles"].astype(np.int64))


@pytest.mark.parametrize("name", SAMPLES)
@pytest.mark.parametrize("level", [0, 3, 1000])
def test_sample_meshes_by_uneven_chunks_give_the_one_shot_json(name, level):
    mesh = read_mesh(sample_path(name))
    ref = one_shot(mesh, level)
    lean = C.read_mesh_arrays(sample_path(name))
    n = mesh.n_elements
    for k in (n // 5 + 3, n - 1):  # (~13 ms per chunk: chunks of 1 element on the small meshes below)
        assert chunked(lean, k, level) == ref, k
    assert chunked(mesh, n // 2 + 1, level) == ref
    one = C.analyze_chunked(lean, level, chunk_elements=n)
    assert isinstance(one, MeshReport) and one.to_json() == ref  # one chunk: analyze_mesh itself


def test_gmsh_mesh_by_uneven_chunks(gmsh_file):
    mesh = read_mesh(gmsh_file)
    lean = C.read_mesh_arrays(gmsh_file)
    for level, thr in ((0, 20.0), (1, 30.0), (3, 45.0)):
        ref = one_shot(mesh, level, thr)
        for k in (mesh.n_elements // 6 + 1, mesh.n_elements // 2 + 1):
            assert chunked(lean, k, level, thr) == ref, (level, k)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), n=st.integers(3, 40), k=st.integers(3, 40), level=st.sampled_from([0, 1, 4]),
       square=st.sampled_from([1.0, 0.05]))
def test_random_triangle_meshes_by_random_chunks(seed, n, k, level, square):
    mesh = triangle_mesh(seed, n, square)
    assert chunked(mesh, k, level) == one_shot(mesh, level)


def test_chunks_of_one_element():
    mesh = triangle_mesh(11, 8, 0.3)
    for level in (0, 2):
        assert chunked(mesh, 1, level) == one_shot(mesh, level)


def test_similar_elements_across_chunks_are_one_shape():
    pts, tri = grid_mesh(4, 4)  # every element similar (right isosceles): one shape in every chunk
    mesh = from_arrays(pts, tri)
    r = C.analyze_chunked(mesh, 2, chunk_elements=5)
    assert r.distinct_shapes == 1 and r.to_json() == one_shot(mesh, 2)
    pts, tri = grid_mesh(5, 4, jitter=0.3, seed=4)
    assert (pts[0] == 0).all()
    tri2 = np.where(tri == 0, 0, tri + len(pts) - 1)  # a copy turned by 180° about the corner (0, 0)
    mesh = from_arrays(np.vstack([pts, -pts[1:]]), np.vstack([tri, tri2]))
    r = C.analyze_chunked(mesh, 1, chunk_elements=len(tri))  # the second chunk repeats the first's shapes
    assert r.distinct_shapes == len(analyze_mesh(from_arrays(pts, tri)).shapes)  # the copy adds none
    assert r.to_json() == one_shot(mesh, 1)


def test_distinct_rows_are_exact_even_when_every_hash_collides(monkeypatch):
    rows = np.array([[1, 2, 3], [4, 5, 6], [1, 2, 3], [7, 8, 9], [4, 5, 6]], np.uint64)
    flags = np.array([1, 2, 4, 1, 1], np.uint8)
    r, f = C.distinct_rows(rows, flags)
    got = dict(zip(map(tuple, r.tolist()), f.tolist()))
    assert got == {(1, 2, 3): 5, (4, 5, 6): 3, (7, 8, 9): 1}
    monkeypatch.setattr(C, "_row_hash", lambda rows: np.zeros(len(rows), np.uint64))
    r, f = C.distinct_rows(rows, flags)
    assert dict(zip(map(tuple, r.tolist()), f.tolist())) == got
    mesh = triangle_mesh(5, 30)
    assert chunked(mesh, 17, 2) == one_shot(mesh, 2)  # the whole merge with one hash for all


def test_integers_of_different_widths_merge():
    # a chunk of small integer coordinates (squared edges of a few bits: one 64-bit limb) beside a chunk
    # of jittered doubles far away (~100-bit squared edges: two limbs)
    small, ts = grid_mesh(4, 4)
    pts, tri = grid_mesh(3, 2, jitter=0.2, seed=1)
    big = pts * 2.0**40 + 2.0**42
    mesh = from_arrays(np.vstack([small * 4, big]), np.vstack([ts, tri + len(small)]))
    widths = {C._limbs(list(t)).shape[1] // 3 for t in (mesh.triples[:len(ts)], mesh.triples[len(ts):])}
    assert widths == {1, 2}
    for k in (len(ts), 5):
        assert chunked(mesh, k, 2) == one_shot(mesh, 2)


def degenerate_mesh(tmp_path):
    pts = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [2, 0], [3, 0], [2, 1], [3, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 5], [4, 6, 5], [5, 7, 6], [4, 4, 6], [1, 2, 3]])
    return write(tmp_path / "deg.vtu", pts, [("triangle", tri)])


def test_skipped_degenerate_elements_and_element_numbers(tmp_path):
    path = degenerate_mesh(tmp_path)
    mesh = read_mesh(path, skip_degenerate=True)
    ref = one_shot(mesh, 1)
    assert '"reason": "two of its vertices are the same point (4)"' in ref
    for k in (1, 2, 3):
        assert chunked(mesh, k, 1) == ref


def test_a_mesh_with_exact_triples_given_by_chunks():
    from fourtle.core import mesh_fast
    from fourtle.io.mesh_read import TriMesh

    m = read_mesh(sample_path("slivers"))
    mesh = TriMesh(m.points, m.triangles, m.element_ids, [], [], "x", list(m.triples))  # as a refinement gives
    assert not mesh_fast.applies(mesh)
    ref = one_shot(mesh, 1)
    for k in (mesh.n_elements // 3 + 1, mesh.n_elements - 5):
        assert chunked(mesh, k, 1) == ref


def test_two_processes_give_the_same_json():
    mesh = read_mesh(sample_path("lshape"))
    r = C.analyze_chunked(C.read_mesh_arrays(sample_path("lshape")), 2, chunk_elements=400, workers=2)
    assert r.to_json() == one_shot(mesh, 2)
    assert len(r.workers) >= 2 and os_pid() not in r.workers  # ran in other processes
    assert all(v > 0 for v in r.workers.values())


def os_pid():
    import os

    return os.getpid()


@pytest.mark.parametrize("bad", [0, -1, 2.5, "2", True, C.MAX_WORKERS + 1])
def test_bad_worker_counts_and_chunk_sizes_are_sentences(bad):
    mesh = read_mesh(sample_path("lshape"))
    with pytest.raises(InvalidInputError, match="number of workers"):
        C.analyze_chunked(mesh, workers=bad)
    if bad != C.MAX_WORKERS + 1:
        with pytest.raises(InvalidInputError, match="chunk size"):
            C.analyze_chunked(mesh, chunk_elements=bad if bad != 2.5 else 0)


@pytest.fixture(scope="module")
def dask_cluster():
    dd = pytest.importorskip("dask.distributed")
    import logging

    cluster = dd.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", dashboard_address=":0",
                              silence_logs=logging.ERROR)
    yield cluster
    cluster.close()


def test_a_dask_cluster_gives_the_same_json(dask_cluster):
    mesh = read_mesh(sample_path("slivers"))
    r = C.analyze_chunked(mesh, 1, chunk_elements=100, scheduler=dask_cluster.scheduler_address)
    assert r.to_json() == one_shot(mesh, 1)


def test_local_dask_starts_a_cluster(dask_cluster, monkeypatch):
    monkeypatch.setitem(C.LOCAL_DASK, "processes", False)  # threads: quick to start in a test
    mesh = read_mesh(sample_path("lshape"))
    assert C.analyze_chunked(mesh, 0, chunk_elements=300, scheduler="local-dask").to_json() == one_shot(mesh, 0)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "127.0.0.1:1"])
def test_unreachable_scheduler_is_a_sentence(address):
    pytest.importorskip("dask.distributed")
    mesh = read_mesh(sample_path("lshape"))
    with pytest.raises(InvalidInputError, match="No Dask scheduler answers at"):
        C.analyze_chunked(mesh, chunk_elements=5, scheduler=address)


@pytest.mark.parametrize("address", ["http://x:1", "tcp://nohost", "tcp://:80"])
def test_malformed_scheduler_address_is_a_sentence(address):
    pytest.importorskip("dask.distributed")
    with pytest.raises(InvalidInputError, match="is not tcp://host:port"):
        C.analyze_chunked(read_mesh(sample_path("lshape")), chunk_elements=5, scheduler=address)


def test_missing_dask_is_said(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(InvalidInputError, match=r"Dask is not installed.*fourtle\[dask\]"):
        C.analyze_chunked(read_mesh(sample_path("lshape")), chunk_elements=5, scheduler="local-dask")


def test_the_chunks_run_without_qt_or_dask():
    import subprocess
    import sys

    code = ("import sys, fourtle.core.mesh_chunks; "
            "print([m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'PySide6')])")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "[]"
    assert fourtle.FourtleError  # (the package imports)


# ------------------------------------------------------------------ the float-key merge of float-decided chunks
def test_fast_tables_attributes_the_merge_reads():
    # mesh_chunks reads these of mesh_fast (owned by another module): a rename there must fail here, loudly
    from fourtle.core import mesh_fast

    for name in C.FAST_MODULE_NAMES:
        assert hasattr(mesh_fast, name), name
    rep = analyze_mesh(triangle_mesh(3, 20), 1)
    assert isinstance(rep._t, mesh_fast.FastTables)
    for name in C.FAST_TABLE_ATTRIBUTES:
        assert hasattr(rep._t, name), name
    fr, fine, flags, rows, js = C.float_classes(rep)
    assert len(fr) == rep.distinct_shapes_ever and fine.all()
    assert np.count_nonzero(flags & 1) == len(rep.shapes) and np.count_nonzero(flags & 4) == rep._limit_classes()


def repeated_mesh():
    """A jittered grid and a copy of it turned by 180° (similar elements: equal keys in the two chunks)."""
    pts, tri = grid_mesh(5, 4, jitter=0.3, seed=4)
    tri2 = np.where(tri == 0, 0, tri + len(pts) - 1)
    return from_arrays(np.vstack([pts, -pts[1:]]), np.vstack([tri, tri2])), len(tri)


def merged(mesh, k, level, monkeypatch=None):
    r = C.analyze_chunked(mesh, level, chunk_elements=k)
    return r, r.to_json()


def test_equal_keys_across_chunks_are_compared_exactly():
    mesh, half = repeated_mesh()
    for level in (0, 2):
        r, js = merged(mesh, half, level)
        assert js == one_shot(mesh, level)
        assert r.hashed > 0 and r.exact_compared > 0  # every class of the copy is in the first chunk too


def test_keys_the_floats_cannot_use_are_compared_exactly(monkeypatch):
    real = C.float_classes

    def unfit(rep):
        fr, fine, flags, rows, js = real(rep)
        return fr, np.zeros_like(fine), flags, rows, js  # no key fine: all on the exact triples

    monkeypatch.setattr(C, "float_classes", unfit)
    for mesh, k in (repeated_mesh(), (triangle_mesh(7, 30), 13)):
        r, js = merged(mesh, k, 1)
        assert js == one_shot(mesh, 1) and r.exact_compared == r._float_classes.n_classes


def test_forced_key_collisions_are_told_apart_by_hashes_then_exactly(monkeypatch):
    real = C.float_classes

    def one_key(rep):
        fr, fine, flags, rows, js = real(rep)
        return np.where(js == 0, 1.0, fr), fine, flags, rows, js  # every shape one key: one run across chunks

    monkeypatch.setattr(C, "float_classes", one_key)
    mesh = triangle_mesh(9, 40)
    for level in (0, 3):
        r, js = merged(mesh, 11, level)
        assert js == one_shot(mesh, level)
    n0 = int(np.count_nonzero(r._float_classes.js == 0))
    assert r.hashed == n0 and r.exact_compared == 0  # distinct shapes: their hashes prove them distinct
    monkeypatch.setattr(C, "class_hashes", lambda pts, tri, rows, js: np.zeros(len(rows), np.int64))
    r, js = merged(mesh, 11, 3)  # every hash equal too: the shapes on their exact triples
    assert js == one_shot(mesh, 3) and r.exact_compared == n0
    monkeypatch.setattr(C, "class_hashes", lambda pts, tri, rows, js: np.full(len(rows), -1, np.int64))
    r, js = merged(mesh, 11, 3)  # no hash at all
    assert js == one_shot(mesh, 3) and r.exact_compared == n0
    mesh, half = repeated_mesh()  # shapes repeated across chunks under one key: the equal hashes compared
    monkeypatch.setattr(C, "class_hashes", real_hashes)
    r, js = merged(mesh, half, 1)
    assert js == one_shot(mesh, 1) and 0 < r.exact_compared == r.hashed  # (every shape in both chunks)


real_hashes = C.class_hashes


def test_class_hashes_are_equal_for_equal_exact_classes():
    mesh, half = repeated_mesh()
    mesh2 = triangle_mesh(5, 40)
    fc = C._FloatClasses(mesh2.points, mesh2.triangles)
    T = mesh2.n_elements
    rows = np.r_[np.arange(T), np.arange(T)]
    js = np.r_[np.zeros(T, np.int64), np.ones(T, np.int64)]
    h = C.class_hashes(mesh2.points, mesh2.triangles, rows, js)
    trip = fc.exact_class_triples(rows, js)
    assert (h >= 0).all()
    by: dict = {}
    for t, v in zip(trip, h.tolist()):
        if v >= 0:
            by.setdefault(t, set()).add(v)
    assert all(len(v) == 1 for v in by.values())  # equal classes: one hash
    assert len({v for s in by.values() for v in s}) == len(by)  # (and distinct ones apart, on this mesh)
    # similar elements (the turned copy) have equal hashes, from points on another grid
    T2 = mesh.n_elements
    h2 = C.class_hashes(mesh.points, mesh.triangles, np.arange(T2), np.zeros(T2, np.int64))
    assert sorted(h2[:half].tolist()) == sorted(h2[half:].tolist())
    # isosceles and nearly isosceles (the two longest edges too close for the floats: ordered exactly)
    e = 2.0**-50
    pts = np.array([[0, 0], [1, 0], [0.5, 3.0], [0.5 + e, 3.0], [10, 10], [11, 10], [10.5, 13.0]])
    tri = np.array([[0, 1, 2], [0, 1, 3], [4, 5, 6]])
    m3 = from_arrays(pts, tri)
    h3 = C.class_hashes(m3.points, m3.triangles, np.arange(3), np.ones(3, np.int64))
    t3 = C._FloatClasses(m3.points, m3.triangles).exact_class_triples(np.arange(3), np.ones(3, np.int64))
    assert (h3 >= 0).all() and t3[0] != t3[1] and t3[0] == t3[2]
    assert h3[0] == h3[2] and h3[0] != h3[1]


FORKED_CHECK = """
import sys
from fourtle.core import mesh_chunks as C
from fourtle.io.samples import sample_path
sent = []
real = C._chunk_args
C._chunk_args = lambda *a: sent.append(1) or real(*a)  # (a forked child appends to its own list)
r = C.analyze_chunked(C.read_mesh_arrays(sample_path("lshape")), 1, chunk_elements=500, workers=2)
assert C._fork_ok() and not sent and not C._FORKED and r.chunks > 1, (sent, C._FORKED)
sys.stdout.write(r.to_json())
"""


def test_forked_workers_read_the_inherited_mesh_and_forkserver_ones_are_sent_it(monkeypatch):
    import multiprocessing as mp
    import subprocess
    import sys

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork here")
    mesh = read_mesh(sample_path("lshape"))
    ref = one_shot(mesh, 1)
    # in a fresh process (this one may run other tests' threads): two numbers per chunk, the arrays let go
    out = subprocess.run([sys.executable, "-c", FORKED_CHECK], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout == ref
    sent = []
    real = C._chunk_args
    monkeypatch.setattr(C, "_chunk_args", lambda *a: sent.append(1) or real(*a))
    monkeypatch.setattr(C, "_fork_ok", lambda: False)  # (a threaded process: forkserver, chunks sent)
    r = C.analyze_chunked(C.read_mesh_arrays(sample_path("lshape")), 1, chunk_elements=500, workers=2)
    assert r.to_json() == ref and len(sent) == r.chunks > 1


def test_default_chunks_for_several_workers_are_a_multiple_of_them():
    for T, w in ((1_001_467, 2), (100_224, 2), (10_000_000, 2), (777_777, 3)):
        k = C.default_chunk(T, w)
        assert -(-T // k) % w == 0 and 10_000 <= k <= C.DEFAULT_CHUNK_ELEMENTS, (T, w, k)
    assert C.default_chunk(15_000, 2) == 10_000 and C.default_chunk(5, 1) == C.DEFAULT_CHUNK_ELEMENTS
