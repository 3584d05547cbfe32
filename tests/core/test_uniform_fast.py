"""The faster uniform refinement (issue 20 item 2) equals the reference (the code before it,
tests/core/uniform_reference.py) on every output, for sample, gmsh and Triangle meshes, ties,
slivers and extreme coordinates, levels 0-4; and the per-element classes found by floats and
residues equal the exact per-shape tables."""

import numpy as np
import pytest
import uniform_fast_reference as REF
import uniform_reference as ref
from mesh_samples import gmsh_square_with_hole, grid_mesh

from fourtle.core import mesh_analysis, mesh_refine
from fourtle.core.mesh_refine import refine_trimesh
from fourtle.io.mesh_read import from_arrays, read_mesh
from fourtle.io.samples import sample_path

FIELDS = ("points", "triangles", "element", "cls", "shape", "element_ids", "edges")


def triangle_mesh(area, seed=0):
    tr = pytest.importorskip("triangle")
    rng = np.random.default_rng(seed)
    box = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    inner = rng.random((12, 2)) * 0.9 + 0.05
    r = tr.triangulate({"vertices": np.vstack([box, inner])}, f"qa{area}")
    return from_arrays(r["vertices"], r["triangles"])


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    out = {"right grid": from_arrays(*grid_mesh(4, 3)), "slivers": read_mesh(sample_path("slivers"))}
    pts, tri = grid_mesh(6, 3, jitter=0.35, seed=3)
    pts[:, 1] *= 0.08
    out["poor"] = from_arrays(pts, tri)
    pts, tri = grid_mesh(3, 3, jitter=0.2, seed=1)
    for scale in (1e-300, 1e300, 2.0**-60, 3.0**40):  # under/overflowing floats, huge grids, odd scales
        out[f"scaled {scale:g}"] = from_arrays(pts * scale, tri)
    far = pts.copy()
    far[:, 0] += 1e6  # coordinates with few common low bits: large grid integers
    out["far"] = from_arrays(far, tri)
    out["triangle"] = triangle_mesh(0.01)
    out["triangle fine"] = triangle_mesh(0.002, seed=1)
    try:
        import gmsh  # noqa: F401

        out["gmsh"] = read_mesh(gmsh_square_with_hole(tmp_path_factory.mktemp("m") / "sq.msh", 0.2))
    except ImportError:  # pragma: no cover
        pass
    return out


def assert_same(a, b, what):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape, (what, f, x.dtype, y.dtype)
        assert np.array_equal(x, y), (what, f)
    assert a.shapes == b.shapes, what
    assert all(type(v) is int for t in a.shapes for v in t)
    assert (a.level, a.n_mesh_points, a.n_faces) == (b.level, b.n_mesh_points, b.n_faces), what


@pytest.mark.parametrize("L", [0, 1, 2, 3, 4])
def test_equals_the_reference(meshes, L):
    for name, mesh in meshes.items():
        if mesh.n_elements * 4**L > 200_000:
            continue
        assert_same(refine_trimesh(mesh, L), ref.refine_trimesh(mesh, L), (name, L))


@pytest.mark.parametrize("L", [0, 2, 3])
def test_with_a_report_equals_the_reference(meshes, L):
    for name, mesh in meshes.items():
        rep = mesh_analysis.analyze_mesh(mesh, 0)
        assert_same(refine_trimesh(mesh, L, report=rep), ref.refine_trimesh(mesh, L, report=rep), (name, L))


def test_per_element_classes_equal_the_exact_tables(meshes):
    # every element decided by floats and residues has the exact per-shape tables' rows
    decided = 0
    for name, mesh in meshes.items():
        pts, tri = mesh.points, mesh.triangles
        index: dict = {}
        es = np.fromiter((index.setdefault(t, len(index)) for t in mesh.triples), np.int64, mesh.n_elements)
        for L in (1, 2, 4, 7):
            L_sq = mesh_refine._float_edges(pts, tri)[0]
            res = REF._residue_edges(pts, tri)
            roles, unsure = REF._roles_by_residues(pts, tri, L_sq, res)
            np.testing.assert_array_equal(roles, ref.element_roles(pts, tri))
            got = REF._element_classes(L_sq, res, roles, L, unsure)
            want = mesh_refine._per_element_tables(mesh_refine._classes(list(index), L), es, L)
            ok = ~got[4]
            decided += int(ok.sum())
            for g, w in zip(got[:4], want):
                assert np.array_equal(g[ok], w[ok]), (name, L)
    assert decided > 1000  # the floats decide most elements


def test_ties_are_proved_by_residues_not_left_to_the_exact_path():
    # right isosceles elements: |PX| = |QX| exactly, and class 1 equals class 0
    mesh = from_arrays(*grid_mesh(4, 3))
    L_sq = mesh_refine._float_edges(mesh.points, mesh.triangles)[0]
    res = REF._residue_edges(mesh.points, mesh.triangles)
    roles, unsure = REF._roles_by_residues(mesh.points, mesh.triangles, L_sq, res)
    assert not unsure.any()
    count, nx, ra, rb, unsure = REF._element_classes(L_sq, res, roles, 3, unsure)
    assert not unsure.any()
    assert count.tolist() == [1] * mesh.n_elements and (nx[:, 0] == 0).all()


def test_shapes_are_made_on_first_use_only(meshes, monkeypatch):
    mesh = meshes["triangle"]
    calls = []
    real = mesh_refine._classes
    monkeypatch.setattr(mesh_refine, "_classes", lambda t0s, L: calls.append(len(t0s)) or real(t0s, L))
    r = refine_trimesh(mesh, 2)
    # the floats decided every element but a few exact right angles (their own tables): no shapes yet
    made = list(calls)
    assert len(made) <= 1 and sum(made) <= mesh_refine._FEW_LEFT
    shape = r.shape
    assert len(calls) == len(made) + 1 and calls[-1] == len(set(mesh.triples))
    assert r.shape is shape and len(r.shapes) >= len(set(mesh.triples))
    assert len(calls) == len(made) + 1
    monkeypatch.setattr(mesh_refine, "_FEW_LEFT", 0)  # the few by the residues' walk: nothing exact made
    calls.clear()
    r = refine_trimesh(mesh, 2)
    assert calls == []
    r.shape
    assert calls == [len(set(mesh.triples))]


def test_a_mesh_from_points_is_refined_without_its_exact_triples(monkeypatch):
    # from_arrays makes the triples when first read: the refinement reads them for the shapes only
    from fourtle.io import mesh_read

    mesh = triangle_mesh(0.01)
    calls = []
    real = mesh_read.element_triples
    monkeypatch.setattr(mesh_read, "element_triples", lambda *a, **k: calls.append(1) or real(*a, **k))
    r = refine_trimesh(mesh, 2)
    assert calls == []
    assert r.shapes and calls == [1]
    assert_same(r, ref.refine_trimesh(mesh, 2), "lazy triples")
