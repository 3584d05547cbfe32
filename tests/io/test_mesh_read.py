"""Reading meshes (issue 10): every format meshio writes with triangles, and every bad mesh refused."""

import numpy as np
import pytest
from mesh_samples import gmsh_square_with_hole, grid_mesh, write

from fourtle import Triangle
from fourtle.core.errors import FourtleError, MeshError
from fourtle.io.mesh_read import from_arrays, read_mesh


@pytest.mark.parametrize("version", ["2.2", "4.1"])
def test_gmsh_files_of_both_versions(tmp_path, version):
    pytest.importorskip("gmsh")
    m = read_mesh(gmsh_square_with_hole(tmp_path / "sq.msh", 0.15, version))
    assert m.n_elements > 50 and m.points.shape[1] == 2 and not m.skipped
    assert any("line" in n for n in m.notes)  # gmsh writes the boundary lines too: ignored
    assert len(m.triples) == m.n_elements


@pytest.mark.parametrize("ext", ["vtu", "vtk", "obj", "off", "ply", "stl", "msh"])
def test_meshio_formats_give_the_same_shapes(tmp_path, ext):
    pts, tri = grid_mesh(4, 3, jitter=0.3)
    pts3 = np.column_stack([pts, np.zeros(len(pts))])
    m = read_mesh(write(tmp_path / f"g.{ext}", pts3, [("triangle", tri)]))
    assert m.n_elements == len(tri)
    want = sorted(Triangle.from_vertices(pts[t]).squared_edges for t in tri)
    assert sorted(m.triples) == want


def test_gmsh_mesh_triples_are_those_of_the_single_triangle_core(tmp_path):
    pytest.importorskip("gmsh")
    m = read_mesh(gmsh_square_with_hole(tmp_path / "sq.msh", 0.15))
    for t, tr in zip(m.triangles, m.triples):
        assert Triangle.from_vertices(m.points[t]).squared_edges == tr


def test_exact_for_coordinates_of_very_different_sizes():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [3e-300, 1e-300], [1.0, 1e-17]])
    m = from_arrays(pts, [[0, 1, 2], [1, 3, 2]])
    for t, tr in zip(m.triangles, m.triples):
        assert Triangle.from_vertices(pts[t]).squared_edges == tr


def test_planar_3d_mesh_is_accepted_and_a_bent_one_refused(tmp_path):
    pts, tri = grid_mesh(2, 2)
    m = read_mesh(write(tmp_path / "z.vtu", np.column_stack([pts, np.full(len(pts), 2.5)]), [("triangle", tri)]))
    assert m.n_elements == 8 and m.points.shape == (9, 2)
    z = np.zeros(len(pts))
    z[4] = 0.25
    with pytest.raises(MeshError, match=r"not planar: point 4 has z = 0.25 but point 0 has z = 0.0"):
        read_mesh(write(tmp_path / "bent.vtu", np.column_stack([pts, z]), [("triangle", tri)]))


def test_no_triangles(tmp_path):
    pts, _ = grid_mesh(2, 2)
    quads = [[0, 1, 4, 3], [1, 2, 5, 4]]
    with pytest.raises(MeshError, match=r"holds no triangles \(it holds 2 quad cells\)"):
        read_mesh(write(tmp_path / "q.vtu", np.column_stack([pts, np.zeros(9)]), [("quad", quads)]))


def test_other_cells_are_reported_and_ignored(tmp_path):
    pts, tri = grid_mesh(2, 2)
    p3 = np.column_stack([pts, np.zeros(9)])
    m = read_mesh(write(tmp_path / "mix.vtu", p3, [("triangle", tri[:4]), ("quad", [[3, 4, 7, 6]]),
                                                    ("line", [[0, 1], [1, 2]])]))
    assert m.n_elements == 4
    assert m.notes == ["ignored 1 quad cell, 2 line cells: fourtle analyses the triangles",
                       "1 point is on ignored cells only"]


def test_non_finite_coordinates():
    pts, tri = grid_mesh(2, 2)
    pts[3, 1] = np.nan
    with pytest.raises(MeshError, match=r"Point 3 has a coordinate that is not a finite number"):
        from_arrays(pts, tri)


def test_unused_and_duplicate_points():
    pts, tri = grid_mesh(2, 2)
    with pytest.raises(MeshError, match=r"^Point 9 is used by no element"):
        from_arrays(np.vstack([pts, [[5.0, 5.0]]]), tri)
    dup = np.vstack([pts, pts[4:5]])
    tri2 = tri.copy()
    tri2[0, tri2[0] == 4] = 9 if (tri2[0] == 4).any() else tri2[0, 0]
    tri2 = np.vstack([tri2, [[9, 5, 8]]]) if not (tri2 == 9).any() else tri2
    with pytest.raises(MeshError, match=r"Points 4 and 9 are duplicates: both are at \(0.5, 0.5\)"):
        from_arrays(dup, tri2)


def test_point_number_out_of_range():
    pts, tri = grid_mesh(2, 2)
    tri[2, 1] = 40
    with pytest.raises(MeshError, match=r"Element 2 refers to point 40, but the mesh has 9 points"):
        from_arrays(pts, tri)


def _mesh_with_degenerate_1207():
    pts, tri = grid_mesh(30, 30)  # 1 800 elements
    tri = tri.copy()
    tri[1207] = [0, 1, 2]  # three points of the bottom row: collinear
    return pts, tri


def test_degenerate_element_is_named_with_its_number():
    pts, tri = _mesh_with_degenerate_1207()
    with pytest.raises(MeshError, match=r"^Element 1 207 is degenerate: its vertices are collinear"):
        from_arrays(pts, tri)


def test_skip_degenerate_leaves_it_out_and_says_so(tmp_path):
    pts, tri = _mesh_with_degenerate_1207()
    tri[5] = [7, 7, 8]
    path = write(tmp_path / "d.vtu", np.column_stack([pts, np.zeros(len(pts))]), [("triangle", tri)])
    with pytest.raises(MeshError, match=r"d.vtu: element 5 is degenerate: two of its vertices are the same point \(7\) "
                                        r"\(1 more degenerate element"):
        read_mesh(path)
    m = read_mesh(path, skip_degenerate=True)
    assert m.skipped == [(5, "two of its vertices are the same point (7)"), (1207, "its vertices are collinear")]
    assert m.n_elements == 1798 and 1207 not in m.element_ids and 5 not in m.element_ids


def test_unreadable_and_missing_files(tmp_path):
    bad = tmp_path / "bad.msh"
    bad.write_text("this is not gmsh\n")
    with pytest.raises(MeshError, match="meshio cannot read"):
        read_mesh(bad)
    with pytest.raises(MeshError, match="There is no mesh file"):
        read_mesh(tmp_path / "none.vtu")
    assert issubclass(MeshError, FourtleError)
