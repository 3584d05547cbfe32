"""Read a triangulation from a file with meshio and check it before any analysis (issue 10).

Every format meshio reads that holds triangles is accepted: Gmsh ``.msh`` (2.2 and 4.1), ``.vtu``,
``.vtk``, ``.obj``, ``.off``, ``.ply``, ``.stl`` … Points given in 3-D are accepted when every ``z``
is the same number (a plane mesh written by a 3-D format); anything else is refused with a
:class:`~fourtle.core.errors.MeshError` that names what is wrong and where.

Elements are numbered from 0 in the file's order of triangles (all triangle blocks, in order);
points from 0 in the file's order.  Numbers in messages are grouped with spaces ("element 1 207").
"""

from __future__ import annotations

import contextlib
import io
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


def _say(path, text: str) -> str:
    """``path: text`` for a file, else the sentence capitalized."""
    return f"{path}: {text}" if path else text[0].upper() + text[1:]


def from_arrays(points, triangles, *, skip_degenerate: bool = False, path: str | None = None,
                notes: list | None = None, other_cells=()) -> TriMesh:
    """Check points and triangles given as arrays (the same checks as :func:`read_mesh`).

    ``other_cells``: point-number arrays of the cells that are not triangles (ignored, but their
    points are not "unused")."""
    notes = list(notes or [])
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(_say(path, f"the points are not a list of 2-D or 3-D coordinates (shape {pts.shape})."))
    tri = np.asarray(triangles)
    if tri.size == 0:
        raise MeshError(_say(path, "the mesh holds no triangles."))
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise MeshError(_say(path, "the triangles are not a list of three point numbers each."))
    tri = tri.astype(np.int64)
    P = pts.shape[0]
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshError(_say(path, f"point {grouped(i)} has a coordinate that is not a finite number: "
                                   f"{tuple(float(v) for v in pts[i])}."))
    if pts.shape[1] == 3:
        z = pts[:, 2]
        off = z != z[0]
        if off.any():
            i = int(np.argmax(off))
            raise MeshError(_say(path, f"the mesh is not planar: point {grouped(i)} has z = {float(z[i])!r} but "
                                       f"point 0 has z = {float(z[0])!r}; fourtle analyses plane triangulations "
                                       "(constant z)."))
        pts = np.ascontiguousarray(pts[:, :2])
    out = (tri < 0) | (tri >= P)
    if out.any():
        e = int(np.argmax(out.any(axis=1)))
        raise MeshError(_say(path, f"element {grouped(e)} refers to point {grouped(int(tri[out][0]))}, "
                                   f"but the mesh has {grouped(P)} points."))
    used = np.zeros(P, dtype=bool)
    used[tri.ravel()] = True
    on_triangles = int(used.sum())
    for c in other_cells:
        c = np.asarray(c, dtype=np.int64).ravel()
        used[c[(c >= 0) & (c < P)]] = True
    if int(used.sum()) > on_triangles:
        k = int(used.sum()) - on_triangles
        notes.append(f"{grouped(k)} {'point is' if k == 1 else 'points are'} on ignored cells only")
    if not used.all():
        unused = np.flatnonzero(~used)
        more = f" (and {grouped(len(unused) - 1)} more)" if len(unused) > 1 else ""
        raise MeshError(_say(path, f"point {grouped(int(unused[0]))} is used by no element{more}: "
                                   "a triangulation's points are all vertices of its elements."))
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    sp = pts[order]
    same = (sp[1:] == sp[:-1]).all(axis=1)
    if same.any():
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise MeshError(_say(path, f"points {grouped(i)} and {grouped(j)} are duplicates: both are at "
                                   f"({float(pts[i, 0])!r}, {float(pts[i, 1])!r})."))
    triples, degenerate = element_triples(pts, tri)
    ids = np.arange(tri.shape[0], dtype=np.int64)
    skipped: list = []
    if degenerate:
        if not skip_degenerate:
            e, why = degenerate[0]
            more = (f" ({grouped(len(degenerate) - 1)} more degenerate "
                    f"{'element' if len(degenerate) == 2 else 'elements'}; --skip-degenerate leaves them out)"
                    if len(degenerate) > 1 else " (--skip-degenerate leaves it out)")
            raise MeshError(_say(path, f"element {grouped(e)} is degenerate: {why}{more}."))
        skipped = degenerate
        keep = np.ones(tri.shape[0], dtype=bool)
        keep[[e for e, _ in degenerate]] = False
        if not keep.any():
            raise MeshError(_say(path, "every element of the mesh is degenerate."))
        tri, ids = tri[keep], ids[keep]
        triples = [t for t, k in zip(triples, keep) if k]
    return TriMesh(pts, tri, ids, skipped, notes, path, triples)


def read_mesh(path, *, skip_degenerate: bool = False) -> TriMesh:
    """Read and check a plane triangulation; raise :class:`MeshError` with a sentence otherwise."""
    import meshio

    p = Path(os.fspath(path))
    if not p.is_file():
        raise MeshError(f"There is no mesh file {p}." if not p.exists() else f"{p} is not a file.")
    said = io.StringIO()
    try:
        # meshio prints why a format failed and then calls sys.exit(1): keep both to ourselves
        with warnings.catch_warnings(), contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            warnings.simplefilter("ignore")
            m = meshio.read(str(p))
    except (Exception, SystemExit) as e:  # meshio raises many kinds (ReadError, KeyError, ValueError …)
        text = str(e).strip() if not isinstance(e, SystemExit) else ""
        text = text or " ".join(said.getvalue().split()) or type(e).__name__
        raise MeshError(f"meshio cannot read {p} as a mesh: {text.splitlines()[0]}") from None
    blocks, other, other_cells = [], {}, []
    for cb in m.cells:
        if cb.type == "triangle":
            blocks.append(np.asarray(cb.data))
        else:
            other[cb.type] = other.get(cb.type, 0) + len(cb.data)
            if cb.type != "vertex":  # a Gmsh geometry point is no element: its node must be on one
                other_cells.append(cb.data)
    kinds = ", ".join(f"{grouped(n)} {t} {'cell' if n == 1 else 'cells'}" for t, n in other.items())
    if not blocks or sum(len(b) for b in blocks) == 0:
        held = f" (it holds {kinds})" if other else ""
        raise MeshError(f"{p} holds no triangles{held}; fourtle analyses triangulations.")
    notes = [f"ignored {kinds}: fourtle analyses the triangles"] if other else []
    tri = np.concatenate(blocks) if len(blocks) > 1 else blocks[0]
    points = np.asarray(m.points)
    return from_arrays(points, tri, skip_degenerate=skip_degenerate, path=str(p), notes=notes,
                       other_cells=other_cells)


def from_local(local, *, path: str | None = None, notes=()) -> TriMesh:
    """A :class:`~fourtle.core.rivara.LocalMesh` (a locally refined mesh) as a TriMesh: float points
    for drawing, and the exact ``triples`` from its integer grid, so the report of a refined mesh
    stays exact where the float coordinates round."""
    from ..core.rivara import reduced_triples

    T = local.n_elements
    return TriMesh(local.points(), local.triangles.copy(), np.arange(T, dtype=np.int64), [], list(notes), path,
                   reduced_triples(local))
