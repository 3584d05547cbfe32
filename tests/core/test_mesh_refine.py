"""Uniform refinement of a whole mesh (issue 10, part 4) against the single-triangle core, the mesh
report's predictions, and conformity."""

import math
from collections import Counter

import numpy as np
import pytest
from mesh_samples import gmsh_square_with_hole, grid_mesh

from fourtle import Triangle, refine
from fourtle.core import mesh_analysis
from fourtle.core.errors import LevelTooLargeError
from fourtle.core.mesh import child_roles
from fourtle.core.mesh_refine import _classes, element_roles, refine_trimesh
from fourtle.core.orbit import compute_orbit
from fourtle.io.mesh_read import from_arrays, read_mesh
from fourtle.io.samples import sample_path


def analyze_mesh(mesh, level):
    return mesh_analysis.analyze_mesh(mesh, level)


@pytest.fixture(scope="module")
def gmsh_mesh(tmp_path_factory):
    pytest.importorskip("gmsh")
    return read_mesh(gmsh_square_with_hole(tmp_path_factory.mktemp("m") / "sq.msh", 0.2))


def poor_mesh():
    """Stretched jittered grid: obtuse slivers with orbits of up to a dozen classes."""
    pts, tri = grid_mesh(6, 3, jitter=0.35, seed=3)
    pts[:, 1] *= 0.08
    return from_arrays(pts, tri)


def right_grid():
    """Every element right isosceles: every element's roles are decided by ties (exact path)."""
    return from_arrays(*grid_mesh(4, 3))


def all_meshes(gmsh_mesh):
    return [gmsh_mesh, poor_mesh(), right_grid(), read_mesh(sample_path("slivers"))]


def test_every_face_equals_the_single_triangle_refinement(gmsh_mesh):
    for mesh in all_meshes(gmsh_mesh)[:3]:
        for L in range(4):
            r = refine_trimesh(mesh, L)
            F = 4**L
            assert r.triangles.shape == (mesh.n_elements * F, 3) and r.level == L
            np.testing.assert_array_equal(r.element, np.repeat(np.arange(mesh.n_elements), F))
            for e, tri in enumerate(mesh.triangles):
                t = Triangle.from_vertices(mesh.points[tri])
                orbit = compute_orbit(t.squared_edges)
                ref = refine(t, L, orbit=orbit)
                sl = slice(e * F, (e + 1) * F)
                # the same faces (bit-exact vertices, same role order) with the same classes
                want = {tuple(p.ravel()): c for p, c in zip(ref.points[ref.faces], ref.labels.tolist())}
                got = {tuple(p.ravel()): c for p, c in zip(r.points[r.triangles[sl]], r.cls[sl].tolist())}
                assert got == want, (e, L)
                assert [r.shapes[s] for s in r.shape[sl]] == [orbit.triples[j] for j in r.cls[sl]]


def test_shapes_are_distinct_and_start_with_the_elements_shapes(gmsh_mesh):
    for mesh in all_meshes(gmsh_mesh):
        rep = analyze_mesh(mesh, 3)
        r = refine_trimesh(mesh, 3)
        assert len(set(r.shapes)) == len(r.shapes)
        assert r.shapes[:len(rep.shapes)] == list(rep.shapes)
        assert set(r.shape.tolist()) == set(range(len(r.shapes)))  # every shape listed is present


@pytest.mark.parametrize("L", [0, 1, 2, 3])
def test_with_report_equals_without(gmsh_mesh, L):
    for mesh in all_meshes(gmsh_mesh):
        a = refine_trimesh(mesh, L)
        b = refine_trimesh(mesh, L, report=analyze_mesh(mesh, 0))
        for f in ("points", "triangles", "element", "cls", "shape"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
        assert a.shapes == b.shapes


def test_class_tables_equal_child_roles(gmsh_mesh):
    for mesh in all_meshes(gmsh_mesh):
        shapes = list(dict.fromkeys(mesh.triples))
        for L in (1, 3, 12):
            c = _classes(shapes, L)
            for s, t in enumerate(shapes):
                o = compute_orbit(t)
                n = min(L + 1, o.K)
                g = c.first[s] + np.arange(n)
                assert c.j[g].tolist() == list(range(n))
                assert [c.shapes[k] for k in c.shape[g]] == o.triples[:n]
                k = min(L, o.K)
                ra, rb = child_roles(o, k)
                np.testing.assert_array_equal(c.ra[g[:k]], ra)
                np.testing.assert_array_equal(c.rb[g[:k]], rb)
                assert (c.nxt[g[:k]] - c.first[s]).tolist() == [o.next_index(j) for j in range(k)]


def test_element_roles_are_exact_also_for_ties_and_extreme_coordinates(gmsh_mesh):
    meshes = all_meshes(gmsh_mesh)
    pts, tri = grid_mesh(3, 3, jitter=0.2, seed=1)
    for scale in (1e-300, 1e300):  # squared lengths under- or overflow: the exact integer path
        meshes.append(from_arrays(pts * scale, tri))
    for mesh in meshes:
        got = element_roles(mesh.points, mesh.triangles)
        want = [Triangle.from_vertices(mesh.points[t]).roles() for t in mesh.triangles]
        assert got.tolist() == [list(w) for w in want]


def _smallest_angle_deg(p):
    ang = []
    for k in range(3):
        u, w = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        ang.append(np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), (u * w).sum(axis=1))))
    return np.min(ang, axis=0)


@pytest.mark.parametrize("m", [0, 1, 2, 3])
def test_predicted_counts_and_histogram_equal_the_refined_mesh(gmsh_mesh, m):
    for mesh in all_meshes(gmsh_mesh):
        rep = analyze_mesh(mesh, m)
        r = refine_trimesh(mesh, m, report=rep)
        counts = Counter(r.shapes[s] for s in r.shape.tolist())
        assert dict(counts) == rep.class_counts
        # the histogram of the refined mesh's actual float geometry, binned as the report bins
        # (angles rounded to 1e-9°: an exactly 45° face is 44.99999999999999° in floats)
        ang = np.round(_smallest_angle_deg(r.points[r.triangles]), 9)
        edges = rep.histogram["edges_deg"]
        idx = np.clip(np.searchsorted(edges, ang, side="right") - 1, 0, len(edges) - 2)
        assert np.bincount(idx, minlength=len(edges) - 1).tolist() == rep.histogram["level_m"]
        assert math.isclose(ang.min(), rep.smallest_angle_deg["level_m"], abs_tol=1e-6)


def _area(p):
    u, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])


def _edges(tri):
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]])
    return np.unique(np.sort(e, axis=1), axis=0, return_counts=True)


@pytest.mark.parametrize("L", [1, 2, 3])
def test_refined_mesh_is_conforming(gmsh_mesh, L):
    for mesh in all_meshes(gmsh_mesh):
        r = refine_trimesh(mesh, L)
        e0, c0 = _edges(mesh.triangles)
        e1, c1 = _edges(r.triangles)
        assert set(c1.tolist()) == {1, 2}  # every edge in one face (boundary) or two (interior)
        assert (c1 == 1).sum() == (c0 == 1).sum() * 2**L  # each boundary edge split in 2^L
        V0, V1 = mesh.points.shape[0], r.points.shape[0]
        assert V1 - len(e1) + len(r.triangles) == V0 - len(e0) + len(mesh.triangles)  # Euler
        # no duplicate points (exact float equality) and every point used
        assert np.unique(r.points, axis=0).shape[0] == V1
        assert np.array_equal(np.unique(r.triangles), np.arange(V1))
        np.testing.assert_array_equal(r.points[:V0], mesh.points)
        # the faces tile each element: areas add up (float, so approximately)
        np.testing.assert_allclose(np.bincount(r.element, _area(r.points[r.triangles])),
                                   _area(mesh.points[mesh.triangles]), rtol=1e-9)


def test_shared_edge_split_at_the_same_points():
    # two triangles sharing the edge (0,0)-(1,0.3), listed in opposite directions
    pts = np.array([[0.0, 0.0], [1.0, 0.3], [0.2, 0.9], [0.7, -0.6]])
    mesh = from_arrays(pts, np.array([[0, 1, 2], [3, 1, 0]]))
    r = refine_trimesh(mesh, 3)
    on_edge = [set(np.unique(r.triangles[r.element == e]).tolist()) for e in (0, 1)]
    shared = on_edge[0] & on_edge[1]
    assert len(shared) == 2**3 + 1  # the edge's ends and its 7 refined points, once each
    p = r.points[sorted(shared)]
    d, u = p - pts[0], pts[1] - pts[0]
    np.testing.assert_allclose(d[:, 0] * u[1] - d[:, 1] * u[0], 0, atol=1e-15)  # on the edge


def test_memory_limit_is_a_clear_error_before_any_work(gmsh_mesh):
    with pytest.raises(LevelTooLargeError, match=r"Refining 60 elements to level 8 makes 3,932,160 triangles "
                                                 r"and needs about .* MiB, more than the 1 MiB allowed"):
        refine_trimesh(gmsh_mesh, 8, max_bytes=1 << 20)
    with pytest.raises(LevelTooLargeError, match="at most 13"):
        refine_trimesh(gmsh_mesh, 14)
    assert gmsh_mesh.n_elements == 60


@pytest.mark.parametrize("L", [1, 2, 3])
def test_per_topology_faces_equal_the_per_element_descent(gmsh_mesh, monkeypatch, L):
    from fourtle.core import mesh_refine

    for mesh in all_meshes(gmsh_mesh):
        a = refine_trimesh(mesh, L)
        monkeypatch.setattr(mesh_refine, "_TEMPLATE_LEVEL", 0)  # every element descends on its own
        b = refine_trimesh(mesh, L)
        monkeypatch.undo()
        for f in ("points", "triangles", "element", "cls", "shape"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
