import meshio
import numpy as np
import pytest

from fourtle import preset, refine
from fourtle.io.meshes import MeshFormatError, mesh_format, read_labels, write_mesh


@pytest.fixture(scope="module")
def mesh5():
    return refine(preset("T1"), 5)


@pytest.mark.parametrize("ext", [".vtu", ".msh", ".obj"])
def test_level5_round_trip_with_labels(tmp_path, mesh5, ext):
    path = tmp_path / f"t1{ext}"
    write_mesh(mesh5, path)
    m = meshio.read(path)
    faces = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    assert faces.shape == (4**5, 3) and m.points.shape == (mesh5.points.shape[0], 3)
    # the same triangles, in the same order, with the same (bit-exact) vertices
    np.testing.assert_array_equal(m.points[faces][:, :, :2], mesh5.points[mesh5.faces])
    assert np.all(m.points[:, 2] == 0)
    if ext != ".msh":  # MSH numbers nodes by entity (see fourtle.io.meshes)
        np.testing.assert_array_equal(faces, mesh5.faces)
    labels = read_labels(m)
    np.testing.assert_array_equal(labels, mesh5.labels)
    assert set(labels.tolist()) == set(range(6))  # level 5: classes t0 … t5 present


def test_vtu_and_msh_store_labels_as_cell_data(tmp_path, mesh5):
    for ext in (".vtu", ".msh"):
        m = meshio.read(write_and_path(tmp_path, mesh5, ext))
        np.testing.assert_array_equal(np.concatenate(m.cell_data["class"]), mesh5.labels)
    m = meshio.read(tmp_path / "m.msh")
    np.testing.assert_array_equal(np.concatenate(m.cell_data["gmsh:physical"]), mesh5.labels + 1)
    assert len(m.cells) == 6  # one entity per class


def test_obj_groups_are_named_by_class(tmp_path, mesh5):
    text = write_and_path(tmp_path, mesh5, ".obj").read_text()
    groups = [line for line in text.splitlines() if line.startswith("g ")]
    assert groups == [f"g t{j}" for j in range(6)]


def write_and_path(tmp_path, mesh, ext):
    path = tmp_path / f"m{ext}"
    write_mesh(mesh, path)
    return path


@pytest.mark.parametrize("name", ["mesh.stl", "mesh", "mesh.ply"])
def test_unknown_extension_is_refused_clearly(tmp_path, mesh5, name):
    with pytest.raises(MeshFormatError, match=r"use one of \.vtu, \.msh, \.obj"):
        write_mesh(mesh5, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_extension_is_case_insensitive():
    assert mesh_format("A.VTU") == "vtu" and mesh_format("b.Msh") == "gmsh"


def test_failed_write_leaves_old_file(tmp_path, mesh5, monkeypatch):
    path = tmp_path / "m.vtu"
    path.write_bytes(b"old mesh")

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(meshio.Mesh, "write", boom)
    with pytest.raises(Exception, match="No space left"):
        write_mesh(mesh5, path)
    assert path.read_bytes() == b"old mesh"
    assert [p.name for p in tmp_path.iterdir()] == ["m.vtu"]


# --------------------------------------------------------------------------- refined meshes (issue 10)
@pytest.fixture(scope="module")
def refined():
    from fourtle.core.mesh_refine import refine_trimesh
    from fourtle.io.mesh_read import read_mesh
    from fourtle.io.samples import sample_path

    mesh = read_mesh(sample_path("slivers"))
    # renumber the elements as a file with skipped elements would (element_ids not 0 … T-1)
    mesh.element_ids = mesh.element_ids * 3 + 7
    return refine_trimesh(mesh, 2)


@pytest.mark.parametrize("ext", [".vtu", ".vtk", ".msh"])
def test_refined_mesh_round_trip_with_class_shape_element(tmp_path, refined, ext):
    from fourtle.io.meshes import read_refined_data

    path = tmp_path / f"r{ext}"
    assert write_mesh(refined, path) == mesh_format(path)
    m = meshio.read(path)
    faces = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    np.testing.assert_array_equal(faces, refined.triangles)  # same points and faces, same order
    np.testing.assert_array_equal(m.points[:, :2], refined.points)
    assert np.all(m.points[:, 2] == 0)
    d = read_refined_data(m)
    np.testing.assert_array_equal(d["class"], refined.cls)
    np.testing.assert_array_equal(d["shape"], refined.shape)
    np.testing.assert_array_equal(d["element"], refined.element_ids[refined.element])
    assert d["element"].min() == 7


def test_refined_mesh_obj_groups_faces_by_class(tmp_path, refined):
    from fourtle.io.meshes import read_refined_data

    path = tmp_path / "r.obj"
    write_mesh(refined, path)
    m = meshio.read(path)
    faces = np.concatenate([c.data for c in m.cells])
    order = np.argsort(refined.cls, kind="stable")
    np.testing.assert_array_equal(faces, refined.triangles[order])
    np.testing.assert_array_equal(m.points[:, :2], refined.points)
    np.testing.assert_array_equal(read_refined_data(m)["class"], refined.cls[order])
    groups = [line for line in path.read_text().splitlines() if line.startswith("g ")]
    assert groups == [f"g t{j}" for j in np.unique(refined.cls)]
