"""Read a triangulation from a file with meshio and check it before any analysis (issue 10).

Every format meshio reads that holds triangles is accepted: Gmsh ``.msh`` (2.2 and 4.1), ``.vtu``,
``.vtk``, ``.obj``, ``.off``, ``.ply``, ``.stl`` … Points given in 3-D are accepted when every ``z``
is the same number (a plane mesh written by a 3-D format); anything else is refused with a
:class:`~fourtle.core.errors.MeshError` that names what is wrong and where.

Elements are numbered from 0 in the file's order of triangles (all triangle blocks, in order);
points from 0 in the file's order.  Numbers in messages are grouped with spaces ("element 1 207").

Tags (issue 19): the triangles' cell data (``gmsh:physical``, ``gmsh:geometrical`` and any other),
the file's cell sets and physical names (``field_data``), and its line and vertex cells with their
own cell data are kept in ``TriMesh.tags`` (:class:`fourtle.core.tags.MeshTags`), for the
refinements to carry along.  Line and vertex cells are kept when the file names something (a
physical group, a physical name, a cell set or cell data other than Gmsh's entity tags): a Gmsh
file without physical groups holds every curve's segments as a by-product of meshing, and those
are not tags.  A line element that lies on no edge of the triangles is left out (said in the notes).
"""

from __future__ import annotations

import contextlib
import io
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import tags as core_tags  # (every file read makes its tags: imported with the reader, not in its first call)
from ..core.errors import MeshError
from ..core.mesh_analysis import element_triples
from ..core.mesh_fast import _LAZY, degenerate_elements, element_floats, kept_heap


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
    #: the file's cell data, cell sets, physical names and line/vertex cells (None: the file has none)
    tags: object = field(default=None, repr=False)

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])

    def _repr_png_(self) -> bytes:
        """The picture a notebook shows: the elements coloured by their smallest angle."""
        from ..core.png import trimesh_picture

        return trimesh_picture(self)

    def _repr_html_(self) -> str:
        from ..core.png import html_figure, mesh_caption, smallest_deg_of_triples

        low = float(smallest_deg_of_triples(self.triples).min()) if self.triples else None
        return html_figure(self._repr_png_(), mesh_caption(self.n_elements, self.points.shape[0], low,
                                                           f"{self.path}: " if self.path else ""), "mesh")


def _get_triples(self):
    v = self.__dict__.get("_triples")
    if v is _LAZY:  # from the float points, when first read (the report does not need them)
        v = self.__dict__["_triples"] = element_triples(self.points, self.triangles)[0]
    return v


def _set_triples(self, v) -> None:
    self.__dict__["_triples"] = v
    self.__dict__["_triples_from_points"] = v is _LAZY


TriMesh.triples = property(_get_triples, _set_triples, doc="The reduced sorted exact squared edges of each "
                           "triangle (SPEC §2); for a mesh read from float points, made when first read.")


def _say(path, text: str) -> str:
    """``path: text`` for a file, else the sentence capitalized."""
    return f"{path}: {text}" if path else text[0].upper() + text[1:]


def from_arrays(points, triangles, *, skip_degenerate: bool = False, path: str | None = None,
                notes: list | None = None, other_cells=(), _own: bool = False) -> TriMesh:
    """Check points and triangles given as arrays (the same checks as :func:`read_mesh`).

    ``other_cells``: point-number arrays of the cells that are not triangles (ignored, but their
    points are not "unused").  ``_own``: the arrays are the caller's to give (read from a file here),
    not copied."""
    notes = list(notes or [])
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(_say(path, f"the points are not a list of 2-D or 3-D coordinates (shape {pts.shape})."))
    tri = np.asarray(triangles)
    if tri.size == 0:
        raise MeshError(_say(path, "the mesh holds no triangles."))
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise MeshError(_say(path, "the triangles are not a list of three point numbers each."))
    tri = tri.astype(np.int64, copy=not (_own and tri.flags.writeable))
    P = pts.shape[0]
    if not np.isfinite(pts).all():
        bad = ~np.isfinite(pts).all(axis=1)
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
    if int(tri.view(np.uint64).max()) >= P:  # (one pass: a negative number is 2^63 or more as unsigned)
        out = (tri < 0) | (tri >= P)
        e = int(np.argmax(out.any(axis=1)))
        raise MeshError(_say(path, f"element {grouped(e)} refers to point {grouped(int(tri[out][0]))}, "
                                   f"but the mesh has {grouped(P)} points."))
    used = np.zeros(P, dtype=bool)
    used[tri.ravel()] = True
    on_triangles = int(used.sum())
    named = False  # (whether other cells name points: only then counted again)
    for c in other_cells:
        c = np.asarray(c, dtype=np.int64).ravel()
        used[c[(c >= 0) & (c < P)]] = True
        named = True
    on_any = int(used.sum()) if named else on_triangles
    if on_any > on_triangles:
        k = on_any - on_triangles
        notes.append(f"{grouped(k)} {'point is' if k == 1 else 'points are'} on ignored cells only")
    if on_any < P:
        unused = np.flatnonzero(~used)
        more = f" (and {grouped(len(unused) - 1)} more)" if len(unused) > 1 else ""
        raise MeshError(_say(path, f"point {grouped(int(unused[0]))} is used by no element{more}: "
                                   "a triangulation's points are all vertices of its elements."))
    dup = _duplicate_points(pts)
    if dup is not None:
        i, j = dup
        raise MeshError(_say(path, f"points {grouped(i)} and {grouped(j)} are duplicates: both are at "
                                   f"({float(pts[i, 0])!r}, {float(pts[i, 1])!r})."))
    *floats, order = element_floats(pts, tri, order=True)
    degenerate = degenerate_elements(pts, tri, floats)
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
    if not _own and isinstance(points, np.ndarray) and np.may_share_memory(pts, points):
        pts = pts.copy()  # the mesh's own points: the caller's array may change after the checks
    # read-only: the checks, the floats kept below and every triple made later are of these points
    # (the triangles are the mesh's own already: copied from a caller's array, see above)
    pts.flags.writeable = False
    out = TriMesh(pts, tri, ids, skipped, notes, path, _LAZY)  # triples: made when first read
    if not degenerate:  # the report's first floats (it takes them: not kept with the mesh)
        out.__dict__["_floats"] = tuple(floats)
        out.__dict__["_edge_order"] = order  # (the uniform refinement's, with the sorted squared edges)
    return out


_H1, _H2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F)


def _duplicate_points(pts: np.ndarray):
    """The two smallest point numbers of the smallest point (by x, then y) that is there twice or
    more, or None.  Equal points have equal 32-bit hashes of their coordinates (``-0.0`` as
    ``0.0``): one sort of the hashes (no lexsort of every point) finds the candidates, and only
    they are sorted by coordinates (equal points are next to each other there: other candidates
    whose hash is the same do not come between them)."""
    with np.errstate(over="ignore"):
        hx = (pts[:, 0] + 0.0).view(np.uint64)  # (+ 0.0: -0.0 becomes 0.0, equal as floats)
        hy = (pts[:, 1] + 0.0).view(np.uint64)
        h = hx * _H1 + (hy ^ (hy >> np.uint64(29))) * _H2
    h ^= h >> np.uint64(32)
    h = h.astype(np.uint32).view(np.int32)  # 32 bits of it (sorted twice as fast; a few more candidates)
    hs = np.sort(h)
    rep = hs[1:][hs[1:] == hs[:-1]]
    if not len(rep):
        return None
    cand = _positions_in(h, rep)  # (ascending: the lexsort below keeps their order on ties)
    sub = pts[cand]
    order = cand[np.lexsort((sub[:, 1], sub[:, 0]))]
    sp = pts[order]
    same = (sp[1:] == sp[:-1]).all(axis=1)
    if not same.any():
        return None
    k = int(np.argmax(same))
    return tuple(sorted((int(order[k]), int(order[k + 1]))))


def _positions_in(h: np.ndarray, rep: np.ndarray) -> np.ndarray:
    """``np.flatnonzero(np.isin(h, rep))`` for int32 ``h`` and sorted int32 ``rep``: the positions
    whose top 20 bits are some ``rep``'s (one gather from a table of 2^20), then a binary search in
    ``rep`` for these few.  np.isin sorts all of ``h`` again once ``rep`` has more than
    ~10·len(h)^0.145 values (a 10 M-element mesh's 5 M points: ~2 900 chance equal hashes, 1.0 s
    against 0.03 s for 500 k points)."""
    top = np.zeros(1 << 20, dtype=bool)
    top[rep.view(np.uint32) >> np.uint32(12)] = True
    maybe = np.flatnonzero(top[h.view(np.uint32) >> np.uint32(12)])
    hm = h[maybe]
    at = np.searchsorted(rep, hm)
    at[at == len(rep)] = 0
    return maybe[rep[at] == hm]


def read_mesh(path, *, skip_degenerate: bool = False) -> TriMesh:
    """Read and check a plane triangulation; raise :class:`MeshError` with a sentence otherwise."""
    p = Path(os.fspath(path))
    if not p.is_file():
        raise MeshError(f"There is no mesh file {p}." if not p.exists() else f"{p} is not a file.")
    if p.suffix.lower() == ".obj":  # meshio refuses relative indices and v/vt/vn faces
        points, tri, other, other_cells = _read_obj(p)
        return _checked(p, points, tri, other, other_cells, skip_degenerate)
    with kept_heap(p.stat().st_size // _FILE_BYTES_PER_ELEMENT):
        return _read_meshio(p, skip_degenerate)


#: a binary Gmsh file's size per triangle, about (the size that says a mesh is large, before reading it)
_FILE_BYTES_PER_ELEMENT = 48


def _read_meshio(p: Path, skip_degenerate: bool) -> TriMesh:
    import meshio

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
    _check_file(p, m)
    blocks, other, other_cells = [], {}, []
    for cb in m.cells:
        if cb.type == "triangle":
            blocks.append(np.asarray(cb.data))
        else:
            other[cb.type] = other.get(cb.type, 0) + len(cb.data)
            if cb.type != "vertex":  # a Gmsh geometry point is no element: its node must be on one
                other_cells.append(cb.data)
    tri = (np.concatenate(blocks) if len(blocks) > 1 else blocks[0]) if blocks else np.zeros((0, 3), np.int64)
    out = _checked(p, np.asarray(m.points), tri, other, other_cells, skip_degenerate)
    tags = _tags(m, out)
    if tags is not None:
        out.tags = tags
        kept = {"line": len(tags.line), "vertex": len(tags.vertex)}
        if any(kept.values()) and out.notes and out.notes[0].startswith("ignored "):
            rest = {t: n for t, n in other.items() if not kept.get(t)}
            kinds = ", ".join(f"{grouped(n)} {t} {'cell' if n == 1 else 'cells'}" for t, n in rest.items())
            out.notes[0:1] = [f"ignored {kinds}: fourtle analyses the triangles"] if rest else []
        said = " and ".join(f"{grouped(n)} {t} {'cell' if n == 1 else 'cells'}" for t, n in kept.items() if n)
        if said:
            out.notes.append(f"kept {said} with their tags")
        out.notes += tags.notes
    return out


_KINDS = {"triangle": 3, "line": 2, "vertex": 1}
_ENTITY_DATA = ("gmsh:physical", "gmsh:geometrical")


def _tags(m, mesh: TriMesh):
    """The :class:`~fourtle.core.tags.MeshTags` of a meshio mesh read into ``mesh`` (or None)."""
    names = {str(k): (int(np.ravel(v)[0]), int(np.ravel(v)[1])) for k, v in (m.field_data or {}).items()
             if np.size(v) >= 2}
    sets = {k: v for k, v in (m.cell_sets or {}).items() if not str(k).startswith("gmsh:")}
    per: dict = {k: {"cells": [], "data": {}, "sets": {}} for k in _KINDS}
    for b, cb in enumerate(m.cells):
        if cb.type not in _KINDS:
            continue
        d = per[cb.type]
        d["cells"].append(np.asarray(cb.data, np.int64).reshape(-1, _KINDS[cb.type]))
        N = len(cb.data)
        for name, arrays in m.cell_data.items():
            a = np.asarray(arrays[b])
            if a.shape[:1] == (N,) and a.dtype.kind in "biuf":
                d["data"].setdefault(name, []).append(a)
        for name, blocks in sets.items():
            mask = np.zeros(N, bool)
            if b < len(blocks) and blocks[b] is not None:
                mask[np.asarray(blocks[b], np.int64)] = True
            d["sets"].setdefault(name, []).append(mask)
    for d in per.values():
        n_blocks = len(d["cells"])
        d["data"] = {k: np.concatenate(v) for k, v in d["data"].items() if len(v) == n_blocks}
        d["sets"] = {k: np.concatenate(v) for k, v in d["sets"].items()}
        d["cells"] = np.concatenate(d["cells"]) if d["cells"] else np.zeros((0, 1), np.int64)
    physical = any(np.any(d["data"].get("gmsh:physical", np.zeros(0)) != 0) for d in per.values())
    other_data = any(k not in _ENTITY_DATA for d in per.values() for k in d["data"])
    named = bool(names) or bool(sets) or physical or other_data
    if not named and not per["triangle"]["data"]:
        return None
    notes = []

    def kind(k, rows=None):
        d = per[k]
        n = d["cells"].shape[0]
        rows = np.arange(n) if rows is None else rows
        return core_tags.CellTags(None if k == "triangle" else d["cells"][rows], {a: v[rows] for a, v in d["data"].items()},
                          {a: v[rows] for a, v in d["sets"].items()}, np.arange(n, dtype=np.int64)[rows],
                          np.zeros(rows.size, np.int8))

    tri = kind("triangle", np.asarray(mesh.element_ids, np.int64))
    data_like = per["triangle"]["data"]
    if named and per["line"]["cells"].shape[0]:
        on = core_tags.lines_on_edges(per["line"]["cells"], mesh.triangles, mesh.points.shape[0])
        if not on.all():
            k = int((~on).sum())
            notes.append(f"left out {grouped(k)} line {'element' if k == 1 else 'elements'} on no edge of the "
                         "triangles")
        line = kind("line", np.flatnonzero(on))
    else:
        line = core_tags.empty_cells(2, data_like)
    if named and per["vertex"]["cells"].shape[0]:
        vertex = kind("vertex")
    else:
        vertex = core_tags.empty_cells(1, data_like)
    return core_tags.MeshTags(tri, line, vertex, names, notes)


def _checked(p: Path, points, tri, other: dict, other_cells, skip_degenerate: bool) -> TriMesh:
    kinds = ", ".join(f"{grouped(n)} {t} {'cell' if n == 1 else 'cells'}" for t, n in other.items())
    if len(tri) == 0:
        held = f" (it holds {kinds})" if other else ""
        raise MeshError(f"{p} holds no triangles{held}; fourtle analyses triangulations.")
    notes = [f"ignored {kinds}: fourtle analyses the triangles"] if other else []
    return from_arrays(points, tri, skip_degenerate=skip_degenerate, path=str(p), notes=notes,
                       other_cells=other_cells, _own=True)


# ------------------------------------------------------------------ what meshio does not check
# meshio rewrites some malformed files into valid-looking meshes: a Gmsh node tag 0 becomes the
# last node (its tag − 1 indexes from the end), an ASCII VTK index is cast to int32 (2⁶² → 0), a
# truncated ASCII STL loses its last facets.  Where the file is text, its own numbers are read
# again (as Python integers, before any cast) and compared with what meshio returned.

def _bad(p: Path, text: str) -> MeshError:
    return MeshError(f"{p}: {text}")


def _check_file(p: Path, m) -> None:
    with open(p, "rb") as f:
        head = f.read(512)
    ext = p.suffix.lower()
    if ext == ".msh" and head.lstrip().startswith(b"$MeshFormat"):
        _check_gmsh(p)
    elif ext == ".vtk" and b"ASCII" in head.upper().split(b"\n", 3)[2:3] + head.upper().split(b"\r\n", 3)[2:3]:
        _check_vtk(p)
    elif ext == ".stl" and head.lstrip().lower().startswith(b"solid") and _is_text(head):
        _check_stl(p, m)


def _is_text(head: bytes) -> bool:
    return b"\0" not in head and all(b < 128 for b in head)


def _tokens(p: Path):
    with open(p, "r", encoding="utf-8", errors="replace") as f:
        return f.read()


def _check_stl(p: Path, m) -> None:
    text = _tokens(p)
    words = text.split()
    facets = sum(1 for w in words if w.lower() == "facet")
    ends = sum(1 for w in words if w.lower() == "endfacet")
    if not words or words[-1].lower() not in ("endsolid",) and "endsolid" not in [w.lower() for w in words[-3:]]:
        raise _bad(p, f"the ASCII STL file is truncated (no endsolid after {grouped(ends)} complete facets).")
    n = sum(len(c.data) for c in m.cells if c.type == "triangle")
    if facets != ends or n != ends:
        raise _bad(p, f"the ASCII STL file holds {grouped(facets)} facets but {grouped(ends)} of them end "
                      f"(meshio read {grouped(n)}): it is truncated or malformed.")


def _ints(words, i: int, n: int, p: Path, what: str) -> list:
    out = words[i:i + n]
    if len(out) < n:
        raise _bad(p, f"the file ends inside its {what}.")
    try:
        return [int(w) for w in out]
    except ValueError:
        raise _bad(p, f"its {what} holds a value that is not a whole number.") from None


def _check_vtk(p: Path) -> None:
    words = _tokens(p).split()
    up = [w.upper() for w in words]
    if "POINTS" not in up or "CELLS" not in up:
        return
    n_points = _ints(words, up.index("POINTS") + 1, 1, p, "POINTS header")[0]
    i = up.index("CELLS")
    a, b = _ints(words, i + 1, 2, p, "CELLS header")
    if i + 3 < len(up) and up[i + 3] == "OFFSETS":  # VTK 5.1: offsets, then the connectivity
        j = i + 5 + a
        if j >= len(up) or up[j] != "CONNECTIVITY":
            raise _bad(p, "its CELLS section has no CONNECTIVITY after the offsets.")
        conn = _ints(words, j + 2, b, p, "CELLS connectivity")
    else:  # VTK 4.2: each cell is its size, then its point numbers
        flat = _ints(words, i + 3, b, p, "CELLS section")
        conn, k = [], 0
        while k < len(flat):
            c = flat[k]
            if c < 0 or k + 1 + c > len(flat):
                raise _bad(p, f"its CELLS section is malformed (a cell of {c} points at value {k}).")
            conn += flat[k + 1:k + 1 + c]
            k += 1 + c
    bad = [v for v in conn if not 0 <= v < n_points]
    if bad:
        raise _bad(p, f"a cell refers to point {_short_int(bad[0])}, but the file has {grouped(n_points)} points.")


def _short_int(v: int) -> str:
    return grouped(v) if abs(v) < 10**30 else f"a number of {len(str(abs(v)))} digits"


def _section(lines: list, name: str):
    try:
        i = lines.index(f"${name}")
        j = lines.index(f"$End{name}", i)
    except ValueError:
        return None
    return lines[i + 1:j]


def _gmsh_is_binary(p: Path) -> bool:
    """The ``$MeshFormat`` line of a Gmsh file says binary (its second number is not 0): read from
    the file's first bytes only (a binary file is not decoded as text; meshio checks it)."""
    with open(p, "rb") as f:
        head = f.read(4096)
    lines = [ln.strip() for ln in head.splitlines()]
    try:
        i = lines.index(b"$MeshFormat")
        w = lines[i + 1].split()
    except (ValueError, IndexError):
        return False  # not in the head: the full check below decides
    return len(w) >= 2 and w[1] != b"0"


def _check_gmsh(p: Path) -> None:
    """Every node an element names is a node of the file (ASCII Gmsh 2.2 and 4.1)."""
    if _gmsh_is_binary(p):
        return
    lines = [ln.strip() for ln in _tokens(p).splitlines()]
    fmt = _section(lines, "MeshFormat")
    if not fmt or len(fmt[0].split()) < 2 or fmt[0].split()[1] != "0":  # binary: meshio's reading
        return
    version = fmt[0].split()[0]
    nodes, elems = _section(lines, "Nodes"), _section(lines, "Elements")
    if nodes is None or elems is None:
        return
    try:
        if version.startswith("2"):
            tags = {int(ln.split()[0]) for ln in nodes[1:] if ln}
            used = []
            for ln in elems[1:]:
                w = ln.split()
                if w:
                    used += [int(v) for v in w[3 + int(w[2]):]]
        else:
            tags, used = set(), []
            k = 1
            while k < len(nodes):
                n = int(nodes[k].split()[3])
                tags.update(int(t) for t in nodes[k + 1:k + 1 + n])
                k += 1 + 2 * n
            k = 1
            while k < len(elems):
                n = int(elems[k].split()[3])
                for ln in elems[k + 1:k + 1 + n]:
                    used += [int(v) for v in ln.split()[1:]]
                k += 1 + n
    except (ValueError, IndexError):
        raise _bad(p, "its $Nodes or $Elements section is malformed.") from None
    bad = [t for t in used if t not in tags]
    if bad:
        raise _bad(p, f"an element refers to node tag {_short_int(bad[0])}, which is not a node of the file.")


def _read_obj(p: Path):
    """Points and faces of a Wavefront OBJ: ``f`` entries ``i``, ``i/t``, ``i//n`` or ``i/t/n``,
    positive (from 1) or negative (relative: −1 is the last point so far)."""
    points, faces = [], []
    with open(p, "r", encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            w = line.split("#", 1)[0].split()
            if not w:
                continue
            try:
                if w[0] == "v":
                    xyz = [float(v) for v in w[1:4]]
                    if len(xyz) < 2:
                        raise ValueError
                    points.append(xyz + [0.0] * (3 - len(xyz)))
                elif w[0] == "f":
                    face = []
                    for item in w[1:]:
                        i = int(item.split("/")[0])
                        if i == 0:
                            raise _bad(p, f"line {grouped(number)}: a face refers to point 0 (OBJ numbers "
                                          "points from 1, or from −1 backwards).")
                        if i < -len(points):
                            raise _bad(p, f"line {grouped(number)}: the relative index {_short_int(i)} goes "
                                          f"back beyond the {grouped(len(points))} points before it.")
                        face.append(i - 1 if i > 0 else len(points) + i)
                    if len(face) < 3:
                        raise _bad(p, f"line {grouped(number)}: a face has fewer than 3 points.")
                    faces.append(face)
            except MeshError:
                raise
            except ValueError:
                raise _bad(p, f"line {grouped(number)} is not a valid {w[0]!r} entry: {line.strip()[:60]!r}.") from None
    n = len(points)
    for e, fc in enumerate(faces):  # before any cast: an index beyond int64 is an error, not a wrap
        bad = [v for v in fc if not 0 <= v < n]
        if bad:
            raise _bad(p, f"face {grouped(e)} refers to point {_short_int(bad[0] + 1)} (from 1), "
                          f"but the file has {grouped(n)} points.")
    tri = np.array([fc for fc in faces if len(fc) == 3], dtype=np.int64).reshape(-1, 3)
    other, other_cells = {}, []
    for fc in faces:
        if len(fc) != 3:
            kind = "quad" if len(fc) == 4 else f"polygon{len(fc)}"
            other[kind] = other.get(kind, 0) + 1
            other_cells.append(np.asarray(fc, dtype=np.int64))
    pts = np.array(points, dtype=np.float64).reshape(-1, 3)
    return pts, tri, other, other_cells


def from_local(local, *, path: str | None = None, notes=()) -> TriMesh:
    """A :class:`~fourtle.core.rivara.LocalMesh` (a locally refined mesh) as a TriMesh: float points
    for drawing, and the exact ``triples`` from its integer grid, so the report of a refined mesh
    stays exact where the float coordinates round."""
    from ..core.rivara import reduced_triples

    T = local.n_elements
    return TriMesh(local.points(), local.triangles.copy(), np.arange(T, dtype=np.int64), [], list(notes), path,
                   reduced_triples(local))
