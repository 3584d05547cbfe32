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


# ------------------------------------------------ issue 17 item 9: what meshio rewrites silently
def _gmsh22(nodes, elements) -> str:
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(nodes))]
    lines += [f"{t} {x} {y} 0" for t, (x, y) in nodes]
    lines += ["$EndNodes", "$Elements", str(len(elements))]
    lines += [f"{i + 1} 2 2 0 1 {' '.join(map(str, e))}" for i, e in enumerate(elements)]
    return "\n".join(lines + ["$EndElements", ""])


SQUARE = [(1, (0, 0)), (2, (1, 0)), (3, (1, 1)), (4, (0, 1))]


def test_gmsh_node_tag_0_is_refused_not_read_as_the_last_node(tmp_path):
    good = tmp_path / "good.msh"
    good.write_text(_gmsh22(SQUARE, [(1, 2, 3), (1, 3, 4)]))
    assert read_mesh(good).n_elements == 2
    bad = tmp_path / "bad.msh"
    bad.write_text(_gmsh22(SQUARE, [(1, 2, 3), (1, 3, 0)]))  # meshio: tag 0 → index −1 → node 4
    with pytest.raises(MeshError, match="node tag 0, which is not a node"):
        read_mesh(bad)
    huge = tmp_path / "huge.msh"
    huge.write_text(_gmsh22(SQUARE, [(1, 2, 3), (1, 3, 2**62 + 4)]))
    with pytest.raises(MeshError, match="node tag|meshio cannot read"):
        read_mesh(huge)


def _vtk(cells: str, n_cells: int, size: int) -> str:
    return ("# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n"
            f"0 0 0 1 0 0 1 1 0 0 1 0\nCELLS {n_cells} {size}\n{cells}\nCELL_TYPES {n_cells}\n"
            + "5\n" * n_cells)


def test_vtk_index_beyond_int32_is_refused_not_cast_to_0(tmp_path):
    ok = tmp_path / "ok.vtk"
    ok.write_text(_vtk("3 0 1 2\n3 0 2 3", 2, 8))
    assert read_mesh(ok).n_elements == 2
    # three cells: 2⁶² + 1 cast to int32 is 1, so without the check the third cell (0 3 1) makes
    # a valid-looking mesh of overlapping triangles
    bad = tmp_path / "bad.vtk"
    bad.write_text(_vtk(f"3 0 1 2\n3 0 2 3\n3 0 3 {2**62 + 1}", 3, 12))
    with pytest.raises(MeshError, match="refers to point 4 611 686 018 427 387 905, but the file has 4 points"):
        read_mesh(bad)


def _stl(n: int) -> str:
    out = ["solid strip"]
    for i in range(n):
        a, b, c = ((i, 0), (i + 1, 0), (i, 1)) if i % 2 == 0 else ((i, 1), (i, 0), (i + 1, 1))
        out += ["facet normal 0 0 1", " outer loop"] + [f"  vertex {x} {y} 0" for x, y in (a, b, c)]
        out += [" endloop", "endfacet"]
    return "\n".join(out + ["endsolid strip", ""])


def test_a_truncated_ascii_stl_is_refused_at_every_cut(tmp_path):
    text = _stl(32)
    full = tmp_path / "full.stl"
    full.write_text(text)
    assert read_mesh(full).n_elements == 32
    refused = 0
    cuts = range(len(text) // 2, len(text) - len("endsolid strip\n"), 13)
    for cut in cuts:
        p = tmp_path / "cut.stl"
        p.write_text(text[:cut])
        with pytest.raises(MeshError):
            read_mesh(p)
        refused += 1
    assert refused == len(cuts) > 50


@pytest.mark.parametrize("faces", ["f -3 -2 -1", "f 1/1/1 2/2/1 3/3/1", "f 1//1 2//1 3//1", "f 1/1 2/2 3/3",
                                   "f -3/-3/-1 -2/-2/-1 -1/-1/-1"])
def test_valid_obj_faces_relative_and_with_texture_and_normals(tmp_path, faces):
    p = tmp_path / "t.obj"
    p.write_text("v 0 0 0\nv 2 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n" + faces + "\n")
    m = read_mesh(p)
    assert m.triangles.tolist() == [[0, 1, 2]]
    assert m.triples == [(5, 4, 1)]


def test_obj_relative_indices_count_back_from_the_points_so_far(tmp_path):
    p = tmp_path / "r.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -2 -1\nv 5 5 0\n")
    with pytest.raises(MeshError, match="point 4 is used by no element"):
        read_mesh(p)
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -1 -2\n")
    assert read_mesh(p).triangles.tolist() == [[0, 1, 2], [1, 3, 2]]


@pytest.mark.parametrize("faces,match", [("f 0 1 2", "point 0"), ("f 1 2 4", "refers to point 4 \\(from 1\\), but the file has 3"),
                                         ("f -4 -2 -1", "line 4: the relative index -4 goes back beyond the 3"),
                                         ("f 1 2 99999999999999999999", "refers to point 99 999 999 999 999 999 999 \\(from 1\\)"), ("f 1 2", "fewer than 3"),
                                         ("f 1 x 3", "not a valid 'f' entry")])
def test_bad_obj_faces_are_refused_with_the_line(tmp_path, faces, match):
    p = tmp_path / "b.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + faces + "\n")
    with pytest.raises(MeshError, match=match):
        read_mesh(p)


def test_obj_quads_are_ignored_cells_as_before(tmp_path):
    p = tmp_path / "q.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 2 5 3 4\n")
    m = read_mesh(p)
    assert m.n_elements == 1 and any("quad" in n for n in m.notes)


# ------------------------------------------------ issue 17 item 7: a named pipe never blocks
@pytest.mark.parametrize("kind", ["mesh", "session"])
def test_a_named_pipe_is_refused_at_once(tmp_path, kind):
    import os
    import subprocess
    import sys

    fifo = tmp_path / "p"
    os.mkfifo(fifo)
    args = ["analyze", "--mesh" if kind == "mesh" else "--session", str(fifo)]
    r = subprocess.run([sys.executable, "-m", "fourtle", *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1
    assert "not a file" in r.stderr or "not a regular file" in r.stderr
