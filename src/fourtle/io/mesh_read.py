"""Read a triangulation from a file with meshio and check it before any analysis (issue 10).

Every format meshio reads that holds triangles is accepted: Gmsh ``.msh`` (2.2 and 4.1), ``.vtu``,
``.vtk``, ``.obj``, ``.off``, ``.ply``, ``.stl`` … Points given in 3-D are accepted when every ``z``
is the same number (a plane mesh written by a 3-D format); anything else is refused with a
:class:`~fourtle.core.errors.MeshError` that names what is wrong and where.

Elements are numbered from 0 in the file's order of triangles (all triangle blocks, in order);
points from 0 in the file's order.  Numbers in messages are grouped with spaces ("element 1 207").
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import MeshError
from ..core.mesh_analysis import element_triples


def grouped(n: int) -> str:
    """``1207`` as ``1 207`` (the issue's way of writing element and point numbers)."""
    return f"{n:,}".replace(",", " ")


@dataclass
class TriMesh:
    """A checked plane triangulation.

    ``points (P, 2) float64``; ``triangles (T, 3)`` int64 indices into ``points``; ``element_ids
    (T,)`` each triangle's number in the file (differs from ``0 … T-1`` only when elements were
    skipped); ``skipped`` the ``(element, reason)`` pairs left out with ``skip_degenerate``;
    ``notes`` sentences about what was ignored (other cell types).  ``triples`` are the reduced
    sorted exact squared edges of each kept triangle (SPEC §2), computed once while checking.
    """

    points: np.ndarray
    triangles: np.ndarray
    element_ids: np.ndarray
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    path: str | None = None
    triples: list | None = field(default=None, repr=False)

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])


def from_arrays(points, triangles, *, skip_degenerate: bool = False, path: str | None = None,
                notes: list | None = None) -> TriMesh:
    """Check points and triangles given as arrays (the same checks as :func:`read_mesh`)."""
    where = f" in {path}" if path else ""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(f"The points{where} are not a list of 2-D or 3-D coordinates (shape {pts.shape}).")
    tri = np.asarray(triangles)
    if tri.size == 0:
        raise MeshError(f"The mesh{where} holds no triangles.")
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise MeshError(f"The triangles{where} are not a list of three point numbers each.")
    tri = tri.astype(np.int64)
    P = pts.shape[0]
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshError(f"Point {grouped(i)}{where} has a coordinate that is not a finite number: "
                        f"{tuple(float(v) for v in pts[i])}.")
    if pts.shape[1] == 3:
        z = pts[:, 2]
        off = z != z[0]
        if off.any():
            i = int(np.argmax(off))
            raise MeshError(f"The mesh{where} is not planar: point {grouped(i)} has z = {z[i]!r} but point 0 has "
                            f"z = {z[0]!r}; fourtle analyses plane triangulations (constant z).")
        pts = np.ascontiguousarray(pts[:, :2])
    out = (tri < 0) | (tri >= P)
    if out.any():
        e = int(np.argmax(out.any(axis=1)))
        raise MeshError(f"Element {grouped(e)}{where} refers to point {grouped(int(tri[out][0]))}, "
                        f"but the mesh has {grouped(P)} points.")
    used = np.zeros(P, dtype=bool)
    used[tri.ravel()] = True
    if not used.all():
        unused = np.flatnonzero(~used)
        more = f" (and {grouped(len(unused) - 1)} more)" if len(unused) > 1 else ""
        raise MeshError(f"Point {grouped(int(unused[0]))}{where} is used by no triangle{more}: "
                        "a triangulation's points are all vertices of its elements.")
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    sp = pts[order]
    same = (sp[1:] == sp[:-1]).all(axis=1)
    if same.any():
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise MeshError(f"Points {grouped(i)} and {grouped(j)}{where} are duplicates: both are at "
                        f"({pts[i, 0]!r}, {pts[i, 1]!r}).")
    triples, degenerate = element_triples(pts, tri)
    ids = np.arange(tri.shape[0], dtype=np.int64)
    skipped: list = []
    if degenerate:
        if not skip_degenerate:
            e, why = degenerate[0]
            more = (f" ({grouped(len(degenerate) - 1)} more degenerate "
                    f"{'element' if len(degenerate) == 2 else 'elements'}; --skip-degenerate leaves them out)"
                    if len(degenerate) > 1 else " (--skip-degenerate leaves it out)")
            raise MeshError(f"Element {grouped(e)}{where} is degenerate: {why}{more}.")
        skipped = degenerate
        keep = np.ones(tri.shape[0], dtype=bool)
        keep[[e for e, _ in degenerate]] = False
        if not keep.any():
            raise MeshError(f"Every element of the mesh{where} is degenerate.")
        tri, ids = tri[keep], ids[keep]
        triples = [t for t, k in zip(triples, keep) if k]
    return TriMesh(pts, tri, ids, skipped, list(notes or []), path, triples)


def read_mesh(path, *, skip_degenerate: bool = False) -> TriMesh:
    """Read and check a plane triangulation; raise :class:`MeshError` with a sentence otherwise."""
    import meshio

    p = Path(os.fspath(path))
    if not p.is_file():
        raise MeshError(f"There is no mesh file {p}." if not p.exists() else f"{p} is not a file.")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = meshio.read(str(p))
    except Exception as e:  # meshio raises many kinds (ReadError, KeyError, ValueError …)
        why = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise MeshError(f"meshio cannot read {p} as a mesh: {why}") from None
    blocks, other = [], {}
    for cb in m.cells:
        if cb.type == "triangle":
            blocks.append(np.asarray(cb.data))
        else:
            other[cb.type] = other.get(cb.type, 0) + len(cb.data)
    kinds = ", ".join(f"{grouped(n)} {t}" for t, n in other.items())
    if not blocks or sum(len(b) for b in blocks) == 0:
        held = f" (it holds {kinds} cells)" if other else ""
        raise MeshError(f"{p} holds no triangles{held}; fourtle analyses triangulations.")
    notes = [f"ignored {kinds} cells: fourtle analyses the triangles"] if other else []
    tri = np.concatenate(blocks) if len(blocks) > 1 else blocks[0]
    points = np.asarray(m.points)
    return from_arrays(points, tri, skip_degenerate=skip_degenerate, path=str(p), notes=notes)
