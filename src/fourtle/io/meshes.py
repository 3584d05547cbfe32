"""The refined mesh as a file for solvers and viewers, written by meshio.

=========  ==========  ===============================================================
extension  format      class labels
=========  ==========  ===============================================================
``.vtu``   VTK XML     cell data ``class`` (int32); ParaView colours by it directly
``.msh``   Gmsh 4.1    cell data ``class``, and one surface entity and physical group
                       ``class + 1`` per class (Gmsh's tags must be positive), so
                       Gmsh lists one group per class
``.obj``   Wavefront   OBJ has no per-face data.  Faces are written grouped by class,
                       one ``g t<j>`` group per class, so viewers that read groups
                       (Blender, MeshLab) and meshio (``obj:group_ids``) see them;
                       the labels are not written as numbers
=========  ==========  ===============================================================

``.vtk`` (legacy VTK) is written like ``.vtu``.

A refined *mesh* (:class:`~fourtle.core.mesh_refine.RefinedTriMesh`, ``fourtle mesh --mesh``) is
written with three cell data arrays: ``class`` (the face's class index in its element's orbit),
``shape`` (index into the refined mesh's distinct shapes) and ``element`` (the parent element's
number in the input file).  VTU/VTK/MSH keep its point and face order (MSH puts every face on one
surface entity, physical group 1); OBJ keeps the points and writes faces grouped by ``class``
(``g t<j>``, stable within a class) and holds no ``shape`` or ``element``.

Points are written with ``z = 0`` (the formats are 3-D).  VTU and OBJ keep fourtle's point
numbering; MSH numbers points by the class entity they are classified on (what Gmsh requires), so
there the same triangles refer to renumbered points.  Files are written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.errors import FourtleError
from .atomic import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    import meshio

    from ..core.mesh import Mesh

# extension -> meshio file_format
FORMATS = {".vtu": "vtu", ".msh": "gmsh", ".obj": "obj", ".vtk": "vtk"}
#: the cell data of a refined mesh, in the order written
REFINED_DATA = ("class", "shape", "element")
LABEL_NAME = "class"


class MeshFormatError(FourtleError):
    """The file name does not say which mesh format to write."""


class MeshWriteError(FourtleError):
    """The mesh file could not be written."""


def mesh_format(path: str | os.PathLike) -> str:
    """The meshio format for ``path`` from its extension, or a clear error."""
    ext = Path(path).suffix.lower()
    try:
        return FORMATS[ext]
    except KeyError:
        got = f"'{ext}'" if ext else "no extension"
        raise MeshFormatError(
            f"Cannot tell the mesh format of {os.fspath(path)} ({got}); "
            f"use one of {', '.join(FORMATS)} (VTK XML, Gmsh MSH, Wavefront OBJ, legacy VTK)."
        ) from None


def labels_written(path: str | os.PathLike, refined: bool = False) -> str:
    """How the class labels end up in a file of this kind (for messages); ``refined``: of a
    refined mesh (class, shape and element)."""
    fmt = mesh_format(path)
    if refined:
        if fmt == "obj":
            return "class as face groups t0, t1, … (OBJ stores no per-face numbers, so no shape or element)"
        return "cell data 'class', 'shape' and 'element'"
    if fmt == "obj":
        return "as face groups t0, t1, … (OBJ stores no per-face numbers)"
    if fmt == "gmsh":
        return f"as cell data '{LABEL_NAME}' and physical groups class + 1"
    return f"as cell data '{LABEL_NAME}'"


def _is_refined(mesh) -> bool:
    return hasattr(mesh, "cls") and hasattr(mesh, "triangles")


def refined_to_meshio(mesh, fmt: str = "vtu") -> "meshio.Mesh":
    """A :class:`meshio.Mesh` of a :class:`~fourtle.core.mesh_refine.RefinedTriMesh` for ``fmt``."""
    import meshio

    pts = np.zeros((mesh.points.shape[0], 3), np.float64)
    pts[:, :2] = mesh.points
    big = mesh.points.shape[0] >= 2**31 or mesh.element_ids.size and int(np.max(mesh.element_ids)) >= 2**31
    faces = np.ascontiguousarray(mesh.triangles, dtype=np.int64 if big else np.int32)
    data = {"class": np.ascontiguousarray(mesh.cls, dtype=np.int32),
            "shape": np.ascontiguousarray(mesh.shape, dtype=np.int64 if len(mesh.shapes) >= 2**31 else np.int32),
            "element": np.asarray(mesh.element_ids, dtype=np.int64 if big else np.int32)[mesh.element]}
    if fmt == "obj":
        order = np.argsort(data["class"], kind="stable")
        cls = data["class"][order]
        bounds = np.flatnonzero(np.diff(cls)) + 1
        return meshio.Mesh(pts, [("triangle", b) for b in np.split(faces[order], bounds)])
    if fmt == "gmsh":
        ones = np.ones(faces.shape[0], np.int32)
        dim_tags = np.column_stack([np.full(pts.shape[0], 2, np.int32), np.ones(pts.shape[0], np.int32)])
        return meshio.Mesh(pts, [("triangle", faces)], point_data={"gmsh:dim_tags": dim_tags},
                           cell_data={**{k: [v] for k, v in data.items()},
                                      "gmsh:physical": [ones], "gmsh:geometrical": [ones.copy()]})
    return meshio.Mesh(pts, [("triangle", faces)], cell_data={k: [v] for k, v in data.items()})


def read_refined_data(m: "meshio.Mesh") -> dict:
    """``{"class": …, "shape": …, "element": …}`` (int64 arrays) of a refined mesh read back by
    meshio; an OBJ gives ``class`` only."""
    if "class" in m.cell_data:
        return {k: np.concatenate(m.cell_data[k]).astype(np.int64) for k in REFINED_DATA if k in m.cell_data}
    return {"class": read_labels(m).astype(np.int64)}


def to_meshio(mesh: "Mesh", fmt: str = "vtu") -> "meshio.Mesh":
    """A :class:`meshio.Mesh` of ``mesh`` laid out for ``fmt`` (see the table above)."""
    import meshio

    if _is_refined(mesh):
        return refined_to_meshio(mesh, fmt)

    pts = np.zeros((mesh.points.shape[0], 3), np.float64)
    pts[:, :2] = mesh.points
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int32)
    labels = np.ascontiguousarray(mesh.labels, dtype=np.int32)
    if fmt == "obj":
        # one block per class; the group lines are added after meshio writes (see _obj_groups)
        blocks = [("triangle", faces[labels == j]) for j in np.unique(labels)]
        return meshio.Mesh(pts, blocks)
    if fmt == "gmsh":
        # Gmsh's physical tags belong to geometric entities, not to elements: one surface
        # entity (and one block) per class, entity tag = physical tag = class + 1
        classes = np.unique(labels)
        blocks = [("triangle", faces[labels == j]) for j in classes]
        tags = [np.full(len(b[1]), j + 1, np.int32) for j, b in zip(classes, blocks)]
        # each node is classified on the entity of one of its faces; meshio writes (and reads
        # back) nodes grouped by entity, so number them in that order here and the file's
        # numbering is the one we write.  Faces and classes keep their order.
        node_entity = np.empty(pts.shape[0], np.int32)
        node_entity[faces.ravel()] = np.repeat(labels + 1, 3)
        order = np.argsort(node_entity, kind="stable")
        new_index = np.empty_like(order)
        new_index[order] = np.arange(order.size)
        pts, node_entity = pts[order], node_entity[order]
        blocks = [(t, new_index[f].astype(np.int32)) for t, f in blocks]
        dim_tags = np.stack([np.full_like(node_entity, 2), node_entity], axis=1)
        return meshio.Mesh(pts, blocks, point_data={"gmsh:dim_tags": dim_tags},
                           cell_data={LABEL_NAME: [t - 1 for t in tags], "gmsh:physical": tags,
                                      "gmsh:geometrical": [t.copy() for t in tags]})
    return meshio.Mesh(pts, [("triangle", faces)], cell_data={LABEL_NAME: [labels]})


def write_mesh(mesh: "Mesh", path: str | os.PathLike) -> str:
    """Write ``mesh`` (a one-triangle :class:`~fourtle.core.mesh.Mesh` or a refined mesh) to ``path``
    in the format its extension names; return that format."""
    fmt = mesh_format(path)
    m = to_meshio(mesh, fmt)
    if fmt == "obj":
        labels = mesh.cls if _is_refined(mesh) else mesh.labels
        write_meshio(m, path, fmt, after=lambda tmp: _obj_groups(tmp, np.unique(labels), [len(c.data) for c in m.cells]))
    else:
        write_meshio(m, path, fmt)
    return fmt


def write_meshio(m: "meshio.Mesh", path: str | os.PathLike, fmt: str, after=None) -> None:
    """Write a meshio mesh atomically in meshio format ``fmt`` (binary; VTU zlib-compressed);
    ``after(tmp)`` runs on the written temporary file before it replaces ``path``."""
    try:
        with atomic_path(path) as tmp:
            if fmt == "obj":
                m.write(tmp, file_format=fmt)
            elif fmt in ("gmsh", "vtk"):
                m.write(tmp, file_format=fmt, binary=True)
            else:
                m.write(tmp, file_format=fmt, binary=True, compression="zlib")
            if after is not None:
                after(tmp)
    except OSError as e:
        raise MeshWriteError(f"Could not write {os.fspath(path)}: {e.strerror or e}.") from None


def _obj_groups(path: Path, classes: np.ndarray, sizes: list[int]) -> None:
    """Insert ``g t<j>`` before each class's run of ``f`` lines in a meshio-written OBJ."""
    starts, n = {}, 0
    for j, size in zip(classes, sizes):
        starts[n] = int(j)
        n += size
    src = path.with_name(path.name + ".src")
    os.replace(path, src)
    try:
        with open(src, "r", encoding="utf-8") as fin, open(path, "w", encoding="utf-8") as fout:
            face = 0
            for line in fin:
                if line.startswith("f "):
                    if face in starts:
                        fout.write(f"g t{starts[face]}\n")
                    face += 1
                fout.write(line)
    finally:
        src.unlink()


def read_labels(m: "meshio.Mesh") -> np.ndarray:
    """The per-face class labels of a mesh read back by meshio from any of the three formats."""
    if LABEL_NAME in m.cell_data:
        return np.concatenate(m.cell_data[LABEL_NAME]).astype(np.int32)
    if "obj:group_ids" in m.cell_data:
        # groups were written for the classes present, which are t0 … t_n without gaps
        return np.concatenate([np.full(len(c.data), g, np.int32)
                               for c, g in zip(m.cells, m.cell_data["obj:group_ids"])])
    raise MeshFormatError("The mesh file holds no class labels.")
