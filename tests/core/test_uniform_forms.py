"""The pieces of the uniform refinement's faster paths (issue 20 item 2) against the exact ones: the
edges by one packed sort equal np.unique's numbering; the class tables by linear forms equal the
exact per-shape tables; orbits that close identically take no residues; the level-1 float codes
equal the codes of the exact roles."""

import numpy as np
import pytest
from mesh_samples import grid_mesh

from fourtle.core import mesh_refine as MR
from fourtle.io.mesh_read import from_arrays, read_mesh
from fourtle.io.samples import sample_path


def triangle_mesh(area, seed=0):
    tr = pytest.importorskip("triangle")
    rng = np.random.default_rng(seed)
    box = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    r = tr.triangulate({"vertices": np.vstack([box, rng.random((12, 2)) * 0.9 + 0.05])}, f"qa{area}")
    return from_arrays(r["vertices"], r["triangles"])


def meshes():
    pts, tri = grid_mesh(6, 3, jitter=0.35, seed=3)
    pts[:, 1] *= 0.08  # obtuse slivers: long orbits
    out = {"triangle": triangle_mesh(0.004), "poor": from_arrays(pts, tri),
           "right grid": from_arrays(*grid_mesh(4, 3)), "slivers": read_mesh(sample_path("slivers"))}
    pts, tri = grid_mesh(3, 3, jitter=0.2, seed=1)
    out["tiny"] = from_arrays(pts * 1e-300, tri)  # floats underflow: the exact path
    return out


def _unique_numbering(tri, V):
    a, b = tri[:, [0, 0, 1]], tri[:, [1, 2, 2]]
    key = (np.minimum(a, b) * V + np.maximum(a, b)).ravel()
    ukey, inv = np.unique(key, return_inverse=True)
    return ukey // V, ukey % V, inv.reshape(-1, 3)


# 0: keys lower·2^vb + higher; "mid": 2^26 + 1 points and 600 positions (10 bits): lower·V + higher
# fits 63 bits with them, the power-of-two key not; 2^30 points: > 63 bits (np.unique)
@pytest.mark.parametrize("V_extra", [0, "mid", 2**30])
def test_edges_by_one_sort_equal_np_unique(V_extra):
    mesh = triangle_mesh(0.004)
    tri = np.asarray(mesh.triangles, np.int64)
    V = mesh.points.shape[0] + (V_extra if V_extra != "mid" else 0)
    if V_extra == "mid":
        tri, V = tri[:200], 2**26 + 1
        ib, vb = (3 * 200 - 1).bit_length(), (V - 1).bit_length()
        assert 2 * vb + ib > 63 >= (V * V - 1).bit_length() + ib
    want = _unique_numbering(tri, V)
    got = MR._edge_numbers(tri, V)
    for g, w in zip(got, want):
        assert g.dtype == np.int64 and np.array_equal(g, w)
    # eid as the numbers of the edges' first points (level 1: V + e; level L: V - 1 + e·(2^L - 1))
    for first, step in ((V, 1), (V - 1, 7)):
        u, w, eid, edges = MR._edge_numbers(tri, V, first, step)
        assert np.array_equal(u, want[0]) and np.array_equal(w, want[1])
        assert eid.dtype == np.int64 and np.array_equal(eid, first + step * want[2])


def test_ranks_of_sorted_keys_equal_np_unique():
    rng = np.random.default_rng(5)
    for key in (np.array([7]), np.array([3, 3, 3]), np.sort(rng.integers(0, 40, 500))):
        rank, distinct = MR._ranks(key)
        u, inv = np.unique(key, return_inverse=True)
        assert np.array_equal(distinct, u) and np.array_equal(rank, inv)
        rank, _ = MR._ranks(key, 11, 3)
        assert np.array_equal(rank, 11 + 3 * inv)


def test_the_barycentric_grids_are_made_once_and_read_only():
    g = MR._grid(3)
    assert MR._grid(3) is g and not g.ii.flags.writeable and not g.lut.flags.writeable
    assert np.array_equal(g.ii, MR._make_grid(3).ii) and np.array_equal(g.jj, MR._make_grid(3).jj)
    assert MR._grid(9) is not MR._grid(9)  # large ones are not kept


def test_refinement_keeps_freed_memory_for_the_next_arrays(monkeypatch):
    from fourtle.core import mesh_fast as F

    calls = []
    monkeypatch.setattr(F, "_HEAP_SET", [])
    monkeypatch.setattr(F, "_MALLOPT", [(lambda k, v: calls.append((k, v)) or 1, None)])
    mesh = from_arrays(*grid_mesh(3, 3))
    MR.refine_trimesh(mesh, 1)
    assert calls == [(-3, 32 << 20), (-1, 64 << 20)]  # M_MMAP_THRESHOLD, M_TRIM_THRESHOLD
    MR.refine_trimesh(mesh, 2)
    assert len(calls) == 2  # once per process
    monkeypatch.setattr(F, "_HEAP_SET", [])
    monkeypatch.setattr(F, "_MALLOPT", [None])  # not glibc, or FOURTLE_KEEP_HEAP=0
    MR.refine_trimesh(mesh, 1)
    assert len(calls) == 2


def test_glibc_mallopt_is_found_unless_turned_off(monkeypatch):
    import os
    import sys

    from fourtle.core import mesh_fast as F

    monkeypatch.setattr(F, "_MALLOPT", [])
    if sys.platform.startswith("linux") and os.confstr("CS_GNU_LIBC_VERSION"):
        f = F._mallopt()
        assert f is not None and f[0](-3, 32 << 20) == 1  # (the value the refinement sets anyway)
        assert f[1](0) in (0, 1)  # malloc_trim: 1 when memory was given back
    monkeypatch.setattr(F, "_MALLOPT", [])
    monkeypatch.setenv("FOURTLE_KEEP_HEAP", "0")
    assert F._mallopt() is None


def _exact_tables(mesh, L):
    index: dict = {}
    es = np.fromiter((index.setdefault(t, len(index)) for t in mesh.triples), np.int64, mesh.n_elements)
    return MR._per_element_tables(MR._classes(list(index), L), es, L)


def test_tables_by_forms_equal_the_exact_tables():
    for name, mesh in meshes().items():
        tri = np.asarray(mesh.triangles, np.int64)
        for L in (0, 2, 5):
            roles, leaves = MR._element_tables(mesh.points, tri, L, lambda i: mesh.triples[i])
            np.testing.assert_array_equal(roles, MR.element_roles(mesh.points, tri), err_msg=name)
            assert (leaves.leaf >= 0).all()
            for g, w in zip(leaves.tables(), _exact_tables(mesh, L)):
                assert np.array_equal(g, w), (name, L)


def test_identical_closures_need_no_residues(monkeypatch):
    # f(f(t)) = t whenever 2(b + c) - a is the longest edge: at level 4 the floats decide the
    # elements with clearly ordered edges and no right angle (before: residues of every element)
    mesh = triangle_mesh(0.004)
    tri = np.asarray(mesh.triangles, np.int64)
    rows, signs = [], []
    real, real_signs = MR._residues, MR._level1_signs
    monkeypatch.setattr(MR, "_residues", lambda p, t, *a: rows.append(len(t)) or real(p, t, *a))
    monkeypatch.setattr(MR, "_level1_signs", lambda p, t, *a: signs.append(len(t)) or real_signs(p, t, *a))
    MR._element_tables(mesh.points, tri, 4, lambda i: mesh.triples[i])
    code, sure = MR._level1_by_floats(mesh.points, tri)  # ties and right angles
    # the float pass's leftovers in one pass of the twelve level-1 signs; the residues only for the
    # ones whose class 1 is not (d, b, c) and new
    assert int((~sure).sum()) <= sum(signs) < mesh.n_elements // 2
    assert sum(rows) < sum(signs) // 4


def test_level1_codes_by_floats_equal_the_exact_roles():
    for name, mesh in meshes().items():
        tri = np.asarray(mesh.triangles, np.int64)
        code, sure = MR._level1_by_floats(mesh.points, tri)
        roles, leaves = MR._element_tables(mesh.points, tri, 1, lambda i: mesh.triples[i])
        _, nx, ra, rb = leaves.tables()
        want = ((roles[:, 0] * 3 + roles[:, 1]) * 81 + (ra[:, 0, 0] * 3 + ra[:, 0, 1]) * 9
                + rb[:, 0, 0] * 3 + rb[:, 0, 1])
        assert np.array_equal(code[sure], want[sure]), name
        assert (nx[sure, 0] == 1).all(), name  # proved: the middle children are of a new class
    assert sure.sum() == 0  # "tiny": underflowing floats prove nothing


def test_level1_in_small_blocks_equals_the_reference(monkeypatch):
    import uniform_reference as ref

    mesh = triangle_mesh(0.004)
    want = ref.refine_trimesh(mesh, 1)
    for block in (7, 64):  # blocks of the float pass and of the faces, the last one short
        monkeypatch.setattr(MR, "_CHUNK", block)
        got = MR.refine_trimesh(mesh, 1)
        for f in ("points", "triangles", "element", "cls", "edges"):
            assert np.array_equal(getattr(got, f), getattr(want, f)), (block, f)


def test_template_faces_in_small_blocks_equal_the_reference(monkeypatch):
    # levels 2-5 gather each element's copy of its template in blocks of 4·_CHUNK / 4^level elements
    import uniform_reference as ref

    mesh = triangle_mesh(0.004)
    for level in (2, 3):
        want = ref.refine_trimesh(mesh, level)
        for block in (7, 64):  # one element per block; several, the last one short
            monkeypatch.setattr(MR, "_CHUNK", block)
            got = MR.refine_trimesh(mesh, level)
            for f in ("points", "triangles", "element", "cls", "edges"):
                assert np.array_equal(getattr(got, f), getattr(want, f)), (level, block, f)
