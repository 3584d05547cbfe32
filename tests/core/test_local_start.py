"""The start of a local refinement (``rivara.from_trimesh``) against the code it replaced: the
vectorized grid, the largest magnitude from the floats and the float-filtered longest edges give
the same mesh bit for bit; with the mesh's report the elements' triples and the distinct count
are the report's, equal to those computed from the integers (the workspace opens a mesh so)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import Delaunay

from fourtle.core import rivara as R
from fourtle.core.mesh_analysis import analyze_mesh, grid, grid_objects
from fourtle.io.mesh_read import from_arrays, read_mesh

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import gmsh_square_with_hole, grid_mesh  # noqa: E402

MESHES = Path(__file__).parents[2] / "src" / "fourtle" / "resources" / "meshes"


def reference_start(mesh):
    """``from_trimesh`` before this change: the Python-loop grid, four reductions for the largest
    magnitude, every longest edge from the exact integers."""
    pts = np.asarray(mesh.points, dtype=np.float64)[:, :2]
    ints, exp = grid(pts)
    X = R._coords(np.array(ints[0::2], dtype=object))
    Y = R._coords(np.array(ints[1::2], dtype=object))
    tri = np.ascontiguousarray(mesh.triangles, dtype=np.int64)
    return X, Y, exp, R._top(X, Y), R._longest(X, Y, tri), R._floats(X, Y, exp)


def _delaunay(n, seed, scale=1.0, shift=0.0):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2))
    return from_arrays(p * scale + shift, Delaunay(p).simplices)  # (triangulated before scaling)


def _meshes(tmp_path):
    pts, tri = grid_mesh(5, 4)
    return {
        "hole": read_mesh(gmsh_square_with_hole(tmp_path / "hole.msh", size=0.2)),
        "slivers": read_mesh(MESHES / "slivers.msh"),
        "lshape": read_mesh(MESHES / "lshape.msh"),
        "far": _delaunay(80, 1, scale=1e-3, shift=1e6),  # large integers: Python objects
        "tiny": _delaunay(60, 2, scale=1e-300),
        "small grid": from_arrays(pts * 4, tri),  # int64 coordinates, isosceles ties
        "negative": from_arrays(-(pts * 3 + 0.5), tri),
    }


@pytest.mark.parametrize("values", [
    np.array([0.0, 0.0, 0.0]),
    np.array([0.0, -0.0, 3.0, -5.5, 1e-310, -2.0**-1074, 7.0e300, 0.1]),
    np.random.default_rng(3).standard_normal(500) * 10.0 ** np.random.default_rng(4).integers(-30, 30, 500),
])
def test_grid_objects_equal_grid(values):
    ints, k = grid(values)
    obj, k2 = grid_objects(values)
    assert k2 == k
    assert obj.dtype == object and obj.tolist() == ints
    assert all(type(v) is int for v in obj.tolist())


def test_start_equals_reference(tmp_path):
    for name, mesh in _meshes(tmp_path).items():
        X, Y, exp, top, longest, P = reference_start(mesh)
        lm = R.from_trimesh(mesh)
        assert lm.exp == exp and lm.xy.top == top, name
        x, y = lm.X, lm.Y
        assert x.dtype == X.dtype and x.tolist() == X.tolist() and y.tolist() == Y.tolist(), name
        assert np.array_equal(lm.longest, longest), name
        assert np.array_equal(lm.points(), P), name
        full = lm.xy.full
        assert full[0] == exp and full[1].dtype == X.dtype and full[1].tolist() == X.tolist(), name


def test_start_from_the_report_equals_the_integers(tmp_path):
    for name, mesh in _meshes(tmp_path).items():
        plain = R.from_trimesh(mesh)
        rep = analyze_mesh(mesh, 0)
        given = R.from_trimesh(mesh, report=rep)
        assert "triples" in given.cache, name
        assert given.cache["triples"] == R.reduced_triples(plain), name
        assert R.stats(given).as_dict() == R.stats(plain).as_dict(), name
        # and a step from each: the same mesh and statistics (kept elements carry the triples)
        rng = np.random.default_rng(7)
        mark = rng.random(plain.n_elements) < 0.3
        a, ia = R.refine_step(plain, mark)
        b, ib = R.refine_step(given, mark)
        assert ia == ib and np.array_equal(a.triangles, b.triangles), name
        assert R.reduced_triples(a) == R.reduced_triples(b), name
        assert R.stats(a, ia).as_dict() == R.stats(b, ib).as_dict(), name


def test_a_report_of_another_mesh_is_not_taken(tmp_path):
    m = _meshes(tmp_path)
    lm = R.from_trimesh(m["lshape"], report=analyze_mesh(m["hole"], 0))
    assert "triples" not in lm.cache and "distinct" not in lm.cache
    # the same elements and element count, another shape (a square stretched 3x): not its report
    pts, tri = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), np.array([[0, 1, 2], [0, 2, 3]])
    square, stretched = from_arrays(pts, tri), from_arrays(pts * [3.0, 1.0], tri)
    lm = R.from_trimesh(stretched, report=analyze_mesh(square, 0))
    assert "triples" not in lm.cache
    assert R.reduced_triples(lm) == [(10, 9, 1), (10, 9, 1)]
    assert R.from_trimesh(square, report=analyze_mesh(square, 0)).cache["triples"] == [(2, 1, 1), (2, 1, 1)]


def test_the_uniform_refinement_takes_only_its_own_meshs_report():
    from fourtle.core.mesh_refine import refine_trimesh

    pts, tri = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), np.array([[0, 1, 2], [0, 2, 3]])
    square, stretched = from_arrays(pts, tri), from_arrays(pts * [3.0, 1.0], tri)
    want = refine_trimesh(from_arrays(pts * [3.0, 1.0], tri), 2)
    got = refine_trimesh(stretched, 2, report=analyze_mesh(square, 0))  # the square's: not taken
    assert got.shapes == want.shapes and np.array_equal(got.shape, want.shape)
    assert np.array_equal(got.cls, want.cls) and np.array_equal(got.triangles, want.triangles)
    own = refine_trimesh(stretched, 2, report=analyze_mesh(stretched, 0))
    assert own.shapes == want.shapes and np.array_equal(own.cls, want.cls)
