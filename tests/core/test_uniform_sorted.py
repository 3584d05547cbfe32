"""The uniform refinement's level-1 float pass from the squared edges ``from_arrays`` already sorted for
its checks (issue 20 item 2): ``element_floats`` with the order of the unsorted ones, read (not taken)
by ``refine_trimesh``, whose codes equal the pass from the points, bit for bit, and whose result equals
the refinement of a mesh without them."""

import numpy as np
import pytest
from mesh_samples import grid_mesh
from test_uniform_forms import meshes

from fourtle.core import mesh_fast as MF
from fourtle.core import mesh_refine as MR
from fourtle.io.mesh_read import from_arrays


def _order(pts, tri):
    e01, e12, e02 = MR._squared_edges(pts, tri)
    return (4 * (e01 > e12) + 2 * (e01 > e02) + (e12 > e02)).astype(np.uint8)


def test_element_floats_order_is_the_order_of_the_unsorted_squared_edges():
    pts, tri = grid_mesh(7, 5, jitter=0.3, seed=2)
    rng = np.random.default_rng(0)
    tri = np.concatenate([tri, rng.integers(0, len(pts), (200, 3))])  # every order, repeated vertices too
    plain = MF.element_floats(pts, tri)
    *got, order = MF.element_floats(pts, tri, order=True)
    assert all(np.asarray(a).tobytes() == np.asarray(b).tobytes() for a, b in zip(got[1:], plain[1:]))
    assert all(a.tobytes() == b.tobytes() for a, b in zip(got[0], plain[0]))
    assert order.dtype == np.uint8 and np.array_equal(order, _order(pts, tri))
    assert set(order.tolist()) >= {0, 1, 3, 4, 6, 7}  # the six strict orders (2 and 5 are cyclic)


@pytest.mark.parametrize("name", ["triangle", "poor", "right grid", "slivers", "tiny"])
def test_codes_from_the_sorted_edges_equal_the_pass_from_the_points(name):
    mesh = meshes()[name]
    pts, tri = np.asarray(mesh.points), np.asarray(mesh.triangles)
    (La, Lb, Lc), order = MR._sorted_edges(mesh, len(tri))
    code, sure = MR._level1_by_sorted(La, Lb, Lc, order)
    want_code, want_sure = MR._level1_by_floats(pts, tri)
    np.testing.assert_array_equal(sure, want_sure)
    np.testing.assert_array_equal(code[sure], want_code[sure])


def test_refine_reads_the_sorted_edges_and_leaves_them_to_the_report(monkeypatch):
    mesh = meshes()["triangle"]
    bare = from_arrays(mesh.points, mesh.triangles)
    del bare.__dict__["_floats"]  # (as after a report: it takes them)
    want = MR.refine_trimesh(bare, 1)
    monkeypatch.setattr(MR, "_level1_by_floats", lambda *a, **k: pytest.fail("the squared edges were computed again"))
    got = MR.refine_trimesh(mesh, 1)
    for k in ("points", "triangles", "element", "cls", "edges", "shape"):
        assert np.array_equal(getattr(got, k), getattr(want, k)), k
    assert "_floats" in mesh.__dict__ and "_edge_order" in mesh.__dict__  # the report's still
    assert MR._sorted_edges(bare, bare.n_elements) is None
    assert MR._sorted_edges(mesh, mesh.n_elements + 1) is None  # not this mesh's


@pytest.mark.parametrize("level", [2, 3])
@pytest.mark.parametrize("name", ["triangle", "poor", "right grid", "slivers", "tiny"])
def test_levels_above_one_read_the_sorted_edges_too(monkeypatch, name, level):
    """Above level 1 the float pass of the element tables reads the squared edges from_arrays sorted
    (not the points again), with the same result as a mesh without them."""
    mesh = meshes()[name]
    bare = from_arrays(mesh.points, mesh.triangles)
    del bare.__dict__["_floats"]
    want = MR.refine_trimesh(bare, level)
    seen = []
    real = MR._level1_by_sorted
    monkeypatch.setattr(MR, "_level1_by_floats", lambda *a, **k: pytest.fail("the squared edges were computed again"))
    monkeypatch.setattr(MR, "_level1_by_sorted", lambda *a, **k: seen.append(len(a[0])) or real(*a, **k))
    got = MR.refine_trimesh(mesh, level)
    assert sum(seen) == mesh.n_elements
    for k in ("points", "triangles", "element", "cls", "edges", "shape"):
        assert np.array_equal(getattr(got, k), getattr(want, k)), k
