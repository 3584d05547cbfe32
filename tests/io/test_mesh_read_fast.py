"""The Gmsh check reads a binary file's head only (issue 20 item 1): the $MeshFormat line decides."""

import meshio
import numpy as np
import pytest

from fourtle.core.errors import MeshError
from fourtle.io import mesh_read
from fourtle.io.mesh_read import read_mesh


def _mesh():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    return meshio.Mesh(pts, [("triangle", np.array([[0, 1, 2], [1, 3, 2]]))])


@pytest.mark.parametrize("binary", [True, False])
def test_binary_flag_from_the_head(tmp_path, binary):
    p = tmp_path / "m.msh"
    meshio.write(str(p), _mesh(), file_format="gmsh", binary=binary)
    assert mesh_read._gmsh_is_binary(p) is binary
    assert read_mesh(p).n_elements == 2


def test_binary_file_is_not_decoded(tmp_path, monkeypatch):
    p = tmp_path / "m.msh"
    meshio.write(str(p), _mesh(), file_format="gmsh", binary=True)
    monkeypatch.setattr(mesh_read, "_tokens", lambda p: (_ for _ in ()).throw(AssertionError("decoded")))
    assert read_mesh(p).n_elements == 2


def test_ascii_file_still_checked(tmp_path):
    p = tmp_path / "m.msh"
    p.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
                 "$Elements\n1\n1 2 2 0 1 1 2 7\n$EndElements\n")
    assert not mesh_read._gmsh_is_binary(p)
    with pytest.raises(MeshError, match="node tag 7|cannot read"):
        read_mesh(p)
