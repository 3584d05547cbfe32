"""``fourtle mesh --mesh FILE --level L -o OUT``: the refined triangulation written with its labels."""

import meshio
import numpy as np
import pytest
from mesh_samples import gmsh_square_with_hole, write

from fourtle.cli import main
from fourtle.core.mesh_refine import refine_trimesh
from fourtle.io.mesh_read import read_mesh
from fourtle.io.meshes import read_refined_data


@pytest.fixture(scope="module")
def msh(tmp_path_factory):
    pytest.importorskip("gmsh")
    return gmsh_square_with_hole(tmp_path_factory.mktemp("m") / "sq.msh", 0.25, version="2.2")


@pytest.mark.parametrize("ext", [".vtu", ".msh"])
def test_mesh_file_refined_and_written(tmp_path, capsys, msh, ext):
    out = tmp_path / f"r{ext}"
    assert main(["mesh", "--mesh", msh, "--level", "2", "-o", str(out)]) == 0
    cap = capsys.readouterr()
    mesh = read_mesh(msh)
    ref = refine_trimesh(mesh, 2)
    m = meshio.read(out)
    np.testing.assert_array_equal(np.concatenate([c.data for c in m.cells]), ref.triangles)
    np.testing.assert_array_equal(m.points[:, :2], ref.points)
    d = read_refined_data(m)
    for k, want in (("class", ref.cls), ("shape", ref.shape), ("element", ref.element)):
        np.testing.assert_array_equal(d[k], want)
    assert cap.out == ""
    assert f"{mesh.n_elements} elements -> {16 * mesh.n_elements:,} triangles" in cap.err
    assert "cell data 'class', 'shape' and 'element'" in cap.err


def test_skip_degenerate_refines_the_rest(tmp_path, capsys):
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 2, 0]]
    src = write(tmp_path / "d.vtu", pts, [("triangle", [[0, 1, 2], [1, 3, 2], [0, 3, 4]])])  # (0,3,4) collinear
    out = tmp_path / "r.vtu"
    assert main(["mesh", "--mesh", src, "--level", "1", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "element 2 is degenerate" in err and not out.exists()
    assert main(["mesh", "--mesh", src, "--level", "1", "--skip-degenerate", "-o", str(out)]) == 0
    assert "skipped 1 degenerate element" in capsys.readouterr().err
    m = meshio.read(out)
    assert sum(len(c.data) for c in m.cells) == 8
    assert sorted(set(read_refined_data(m)["element"].tolist())) == [0, 1]  # the file's numbers


@pytest.mark.parametrize("cells, words", [
    ([("quad", [[0, 1, 3, 2]])], "no triangles"),
    ([("triangle", [[0, 1, 2]])], "used by no element"),
])
def test_bad_mesh_exit_2_one_line_no_output(tmp_path, capsys, cells, words):
    src = write(tmp_path / "bad.vtu", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], cells)
    out = tmp_path / "r.vtu"
    assert main(["mesh", "--mesh", src, "-o", str(out)]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.splitlines()) == 1 and words in cap.err, cap.err
    assert "Traceback" not in cap.err and not out.exists()


def test_misuse_exit_2(tmp_path, capsys, msh):
    out = tmp_path / "r.vtu"
    cases = [
        (["--mesh", str(tmp_path / "none.msh")], "There is no mesh file"),
        (["--mesh", msh, "--preset", "T1"], "not allowed with"),
        (["--mesh", msh, "--level", "13"], "more than the"),  # memory, before any work
        (["--preset", "T1", "--skip-degenerate"], "--skip-degenerate is for a mesh"),
    ]
    for extra, words in cases:
        assert main(["mesh", *extra, "-o", str(out)]) == 2, extra
        err = capsys.readouterr().err
        assert words in err and len(err.splitlines()) == 1, (extra, err)
        assert not out.exists()
    assert main(["mesh", "--mesh", msh, "-o", str(tmp_path / "r.stl")]) == 2
    assert "Cannot tell the mesh format" in capsys.readouterr().err

