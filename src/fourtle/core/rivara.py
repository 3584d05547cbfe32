"""Local 4T-LE refinement with longest-edge propagation (Rivara 1984; Rivara–Iribarren 1996; issue 11).

One step refines the marked elements by the 4T-LE partition and keeps the mesh conforming:

1. every edge of a marked element is to be bisected;
2. closure: an element with an edge to be bisected must have its longest edge bisected too (its
   first cut is the longest-edge bisection), which marks an edge of the neighbour across it, and so
   on — the longest-edge propagation.  The set only grows and is finite, so it terminates;
3. every element is then cut by the pattern of its bisected edges, the longest one first:
   only the longest → 2 triangles (2T-LE), the longest and one other → 3 (3T-LE), all three → the
   4T-LE partition (4 triangles).  Each shared edge is bisected at the same new point on both sides
   (points are numbered by edge, never compared as floats), so the result is conforming.

Exact: coordinates are integers on one power-of-two grid (SPEC §2: a float is ``n·2^k``), the grid
halves only when a midpoint would not be on it, so midpoints are exact, and longest edges are
decided by exact integer squared lengths.  Ties for the longest edge are broken by the fixed order
of the element's edges (SPEC §1: any fixed rule).  Refining every element is one uniform 4T-LE
level.  The work per step is vectorized over elements and edges; only the propagation front is
walked, a few numpy operations per round.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import limits
from .errors import FourtleError
from .mesh_analysis import grid_objects
from .mesh_fast import kept_heap

#: where a triangle of a step came from
KEPT, MARKED, PROPAGATED = 0, 1, 2
ORIGIN_NAMES = ("kept", "marked", "propagation")

#: integer coordinates up to this size keep exact squared lengths in int64 (3·(2·2^30)² < 2^63)
_INT64_SAFE = 1 << 30


@dataclass(frozen=True)
class LocalMesh:
    """A conforming triangulation on an integer grid: point ``i`` is ``(X[i], Y[i])·2^exp``.

    ``X, Y`` hold Python integers (object arrays) or int64 when small (made from ``xy``, the
    chunks the steps appended, when first asked for); ``triangles (T, 3)``
    int64; ``longest (T,)`` the local index ``k`` of each element's longest edge, the edge
    opposite vertex ``k``; ``origin (T,)`` how the step that made the mesh produced each element
    (:data:`KEPT`, :data:`MARKED`, :data:`PROPAGATED`); ``parent (T,)`` the element of the previous
    mesh it lies in (itself for the initial mesh); ``bisected (K, 3)`` the edges the step bisected,
    each its two point numbers and its midpoint's (``None`` for the initial mesh; the boundary's line
    elements are split by it, :func:`fourtle.core.tags.split_lines`).
    """

    xy: "_Coords"
    exp: int
    triangles: np.ndarray
    longest: np.ndarray
    origin: np.ndarray
    parent: np.ndarray
    step: int = 0
    #: float coordinates ``(P, 2)``, each the exact value rounded (for drawing and the float filter)
    P: np.ndarray | None = None
    #: what was computed once for this mesh (its exact triples, its edges)
    cache: dict = field(default_factory=dict, compare=False, repr=False)
    bisected: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def X(self) -> np.ndarray:
        return self.xy.arrays(self.exp)[0]

    @property
    def Y(self) -> np.ndarray:
        return self.xy.arrays(self.exp)[1]

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])

    @property
    def n_points(self) -> int:
        return self.xy.n

    def points(self) -> np.ndarray:
        """Float coordinates ``(P, 2)`` (each the exact value rounded)."""
        if self.P is not None:
            return self.P
        return _floats(*self.xy.arrays(self.exp), self.exp)

    def _repr_png_(self) -> bytes:
        """The picture a notebook shows: the elements coloured by their smallest angle."""
        from .png import angle_colors, mesh_picture

        return mesh_picture(self.points(), self.triangles, angle_colors(smallest_angles_deg(self)))

    def _repr_html_(self) -> str:
        from .png import html_figure, mesh_caption

        low = float(smallest_angles_deg(self).min()) if self.n_elements else None
        return html_figure(self._repr_png_(), mesh_caption(self.n_elements, self.n_points, low,
                                                           f"after {self.step} local steps: "), "mesh")


@dataclass
class StepStats:
    """What one step did: counts, the smallest angle (degrees, from the exact triples) and shapes."""

    step: int
    elements: int
    points: int
    marked: int
    kept: int
    cut_by_propagation: int
    bisected_edges: int
    from_marked: int
    from_propagation: int
    smallest_angle_deg: float
    distinct_shapes: int
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("step", "elements", "points", "marked", "kept", "cut_by_propagation",
                                           "bisected_edges",
                                           "from_marked", "from_propagation", "smallest_angle_deg",
                                           "distinct_shapes")}
        d.update(self.extra)
        return d


def _to_float(V: np.ndarray, exp: int) -> np.ndarray:
    """``V·2^exp`` as floats, also for integers beyond the float range (then shifted first)."""
    if V.dtype != object:
        return np.ldexp(V.astype(np.float64), exp)
    if V.size == 0:
        return np.zeros(0)
    top = max(abs(int(V.max())), abs(int(V.min())))
    if top.bit_length() < 1000:
        return np.ldexp(V.astype(np.float64), exp)
    out = np.empty(V.size)
    for i, n in enumerate(V.tolist()):
        k = max(0, abs(n).bit_length() - 64)
        out[i] = math.ldexp(float(n >> k), exp + k)
    return out


def _floats(X, Y, exp) -> np.ndarray:
    return np.column_stack([_to_float(X, exp), _to_float(Y, exp)])


_EPS = 2.0**-52


#: elements per block of :func:`_longest_float`: its ~20 temporaries of a block stay in the cache
#: (one pass over the whole mesh per quantity went to memory and back each time: at 7 M elements
#: the function took 2-3 s, in blocks ~1 s, the same answer)
LONGEST_BLOCK = 16384


def _longest_float(P: np.ndarray, tri: np.ndarray):
    """Longest edge from float coordinates where an error bound proves it, and the rows it does not
    (:func:`_longest_float_block`, block after block)."""
    T = tri.shape[0]
    if T <= LONGEST_BLOCK:
        return _longest_float_block(P, tri)
    k, unsure = np.empty(T, np.int8), np.empty(T, bool)
    for i in range(0, T, LONGEST_BLOCK):
        k[i:i + LONGEST_BLOCK], unsure[i:i + LONGEST_BLOCK] = _longest_float_block(P, tri[i:i + LONGEST_BLOCK])
    return k, unsure


def _longest_float_block(P: np.ndarray, tri: np.ndarray):
    """Longest edge from float coordinates where an error bound proves it, and the rows it does not.

    Each float coordinate is the exact one rounded (relative error ≤ 2⁻⁵³); a difference of two of
    them is off by at most ``2ε·M`` (``M`` the largest coordinate magnitude of the element), a
    squared length by ``≈ 4ε·M·(|dx| + |dy|) + 3ε·L``; doubled for safety.  A row is decided when
    its largest float length exceeds each other by more than both bounds; ties (isosceles) and
    anything near a tie, an overflow or an underflow go to the exact integers.  Column by column
    (one pass of numpy per quantity, no ``(T, 3, 2)`` temporaries)."""
    # a vertex's x and y in one gather (one cache line, not two: the points are far apart in memory)
    p0, p1, p2 = (np.take(P, tri[:, j], axis=0) for j in range(3))
    x0, x1, x2, y0, y1, y2 = p0[:, 0], p1[:, 0], p2[:, 0], p0[:, 1], p1[:, 1], p2[:, 1]
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        M = np.maximum(np.maximum(np.maximum(np.abs(x0), np.abs(x1)), np.maximum(np.abs(x2), np.abs(y0))),
                       np.maximum(np.abs(y1), np.abs(y2)))
        L, err = [], []
        for (ax, ay), (bx, by) in (((x2, y2), (x1, y1)), ((x0, y0), (x2, y2)), ((x1, y1), (x0, y0))):
            dx, dy = ax - bx, ay - by
            Lj = dx * dx
            Lj += dy * dy
            np.abs(dx, out=dx)
            np.abs(dy, out=dy)
            dx += dy
            dx *= M
            dx *= 8 * _EPS
            dx += 6 * _EPS * Lj
            dx += 1e-300
            L.append(Lj)
            err.append(dx)
        L0, L1, L2 = L
        b01 = L1 > L0
        k = b01.astype(np.int8)
        top = np.where(b01, L1, L0)
        etop = np.where(b01, err[1], err[0])
        b2 = L2 > top
        k[b2] = 2
        top = np.where(b2, L2, top)
        etop = np.where(b2, err[2], etop)
        sure = np.isfinite(L0) & np.isfinite(L1) & np.isfinite(L2) & (top > 1e-290) & (M < 1e150)
        for j in range(3):
            sure &= (top - L[j] - etop - err[j] > 0) | (k == j)
    return k, ~sure


def _squared_edges(X, Y, tri):
    """``(T, 3)`` squared length of the edge opposite each vertex (exact)."""
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]

    def sq(i, j):
        dx, dy = X[j] - X[i], Y[j] - Y[i]
        return dx * dx + dy * dy

    return np.column_stack([sq(i1, i2), sq(i2, i0), sq(i0, i1)])


def _longest(X, Y, tri, P: np.ndarray | None = None) -> np.ndarray:
    """Local index of the longest edge of each element; ties to the lowest index (exact).

    With float coordinates ``P``, rows the float filter proves are decided in floats, the others
    from the exact integers."""
    if tri.shape[0] == 0:
        return np.empty(0, np.int8)
    if P is not None:
        k, unsure = _longest_float(P, tri)
        if unsure.any():
            k[unsure] = _longest(X, Y, tri[unsure])
        return k
    e = _squared_edges(X, Y, tri)
    k = np.zeros(tri.shape[0], np.int8)
    best = e[:, 0]
    for j in (1, 2):
        better = e[:, j] > best
        k[better] = j
        best = np.where(better, e[:, j], best)
    return k


def _coords(v: np.ndarray) -> np.ndarray:
    """int64 when every value is small enough for exact squared lengths, else Python ints."""
    if v.dtype == object and v.size:
        if max(abs(int(v.max())), abs(int(v.min()))) < _INT64_SAFE:
            return v.astype(np.int64)
        return v
    if v.dtype != object and v.size and int(np.abs(v).max()) >= _INT64_SAFE:
        return v.astype(object)
    return v


class _Coords:
    """The exact coordinates of a chain of meshes, in chunks (one per step: its midpoints).

    Chunk ``c`` holds the points ``off[c] … off[c + 1] - 1`` as ``(Xc, Yc) · 2^ec``; a mesh on the
    finer grid ``2^exp`` reads them shifted by ``ec - exp``.  A step appends its midpoints as one
    chunk and never rewrites the older ones (halving the grid costs nothing), so its work is in
    proportion to the edges it bisects; the whole arrays are made when someone asks for them."""

    __slots__ = ("chunks", "off", "top", "full")

    def __init__(self, chunks: list, top: int):
        self.chunks = chunks
        self.off = np.cumsum([0] + [c[0].shape[0] for c in chunks])
        self.top = top  # max |coordinate| on the finest grid (that of the last chunk's mesh)
        self.full = None  # (exp, X, Y) once made

    @property
    def n(self) -> int:
        return int(self.off[-1])

    def appended(self, mx, my, exp: int, top: int) -> "_Coords":
        return _Coords(self.chunks + [(mx, my, exp)], top)

    def arrays(self, exp: int):
        """``(X, Y)`` on the grid ``2^exp`` (int64 when small, else Python integers)."""
        if self.full is not None and self.full[0] == exp:
            return self.full[1], self.full[2]
        xs, ys = [], []
        limbs = False
        for Xc, Yc, ec in self.chunks:
            if Xc.ndim == 2:
                limbs = True
                Xc, Yc = _from_limbs(Xc), _from_limbs(Yc)
            s = ec - exp
            if s:
                if Xc.dtype != object and self.top >= _INT64_SAFE:
                    Xc, Yc = Xc.astype(object), Yc.astype(object)
                Xc, Yc = Xc << s, Yc << s
            xs.append(Xc)
            ys.append(Yc)
        X = _coords(np.concatenate(xs) if len(xs) > 1 else xs[0])
        Y = _coords(np.concatenate(ys) if len(ys) > 1 else ys[0])
        self.full = (exp, X, Y)
        if not limbs:  # the same values in one chunk: later gathers are one take
            self.chunks = [(X, Y, exp)]
            self.off = np.array([0, X.shape[0]])
        return X, Y

    def gather(self, idx: np.ndarray, exp: int, limbs: bool = False):
        """The exact coordinates of the points ``idx`` on the grid ``2^exp``: int64 when every
        coordinate of the mesh is small enough (sums and squares of differences exact), else
        Python integers; with ``limbs``, ``(n, 2)`` limbs (:func:`_to_limbs`) where the mesh keeps
        its coordinates so (see :attr:`limbs`)."""
        want = "limbs" if limbs and self.limbs else ("object" if self.top >= _INT64_SAFE else "int64")
        if len(self.chunks) == 1:
            return self._gather_chunk(self.chunks[0], idx, exp, want)
        c = np.searchsorted(self.off, idx, side="right") - 1
        shape = (idx.shape[0], 2) if want == "limbs" else idx.shape
        dt = object if want == "object" else np.int64
        x = np.empty(shape, dt)
        y = np.empty(shape, dt)
        for j in np.unique(c).tolist():
            sel = np.flatnonzero(c == j)
            x[sel], y[sel] = self._gather_chunk(self.chunks[j], idx[sel] - self.off[j], exp, want)
        return x, y

    @property
    def limbs(self) -> bool:
        """Whether every chunk holds limbs."""
        return all(c[0].ndim == 2 for c in self.chunks)

    @staticmethod
    def _gather_chunk(chunk, loc, exp: int, want: str):
        Xc, Yc, ec = chunk
        s = ec - exp
        if want == "limbs":  # every chunk holds limbs
            x, y = np.take(Xc, loc, axis=0), np.take(Yc, loc, axis=0)
            return (_limbs_shifted(x, s), _limbs_shifted(y, s)) if s else (x, y)
        if Xc.ndim == 2:
            x, y = _from_limbs(np.take(Xc, loc, axis=0)), _from_limbs(np.take(Yc, loc, axis=0))
        else:
            x, y = Xc[loc], Yc[loc]
        dt = object if want == "object" else np.int64
        x, y = x.astype(dt, copy=False), y.astype(dt, copy=False)
        return (x << s, y << s) if s else (x, y)


def _top(X, Y) -> int:
    """The largest coordinate magnitude (at least 1)."""
    if X.size == 0:
        return 1
    return max(abs(int(X.max())), abs(int(Y.max())), abs(int(X.min())), abs(int(Y.min())), 1)


#: exact coordinates between 2^30 and 2^84 are kept as two int64 limbs, ``v = hi·2^32 + lo`` with
#: ``0 ≤ lo < 2^32`` and ``|hi| < 2^52``, not as Python integers: a step's sums, halvings, parity and float
#: conversion are then int64 operations (a Python integer is a heap object: at 7 M elements a step spent
#: a third of its time in them); the exact squared lengths are still made of Python integers
_LIMB = 32
_LIMB_MASK = (1 << _LIMB) - 1
_LIMBS_TOP = 1 << 84


def _limbs_for(top: int) -> bool:
    """Whether coordinates of magnitude up to ``top`` are kept as limbs."""
    return _INT64_SAFE <= top < _LIMBS_TOP


def _to_limbs(v: np.ndarray) -> np.ndarray:
    """``(n, 2)`` int64 ``[hi, lo]`` of the integers ``v`` (int64 or Python integers below 2^84)."""
    out = np.empty((v.shape[0], 2), np.int64)
    if v.dtype == object:
        out[:, 0] = (v >> _LIMB).astype(np.int64)
        out[:, 1] = (v & _LIMB_MASK).astype(np.int64)
    else:
        out[:, 0] = v >> _LIMB
        out[:, 1] = v & _LIMB_MASK
    return out


def _from_limbs(l: np.ndarray) -> np.ndarray:
    """The Python integers of limbs."""
    return (l[:, 0].astype(object) << _LIMB) + l[:, 1].astype(object)


def _limbs_shifted(l: np.ndarray, s: int) -> np.ndarray:
    """``v·2^s`` of limbs (a new array; ``s ≥ 0``, the result below 2^84)."""
    hi, lo = l[:, 0].copy(), l[:, 1].copy()
    while s > 0:
        k = min(s, _LIMB - 1)
        hi <<= k
        hi += lo >> (_LIMB - k)
        lo <<= k
        lo &= _LIMB_MASK
        s -= k
    return np.column_stack([hi, lo])


def _limbs_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    lo = a[:, 1] + b[:, 1]
    hi = a[:, 0] + b[:, 0]
    hi += lo >> _LIMB
    lo &= _LIMB_MASK
    return np.column_stack([hi, lo])


def _limbs_odd(l: np.ndarray) -> np.ndarray:
    return (l[:, 1] & 1).astype(bool)


def _limbs_half(l: np.ndarray) -> np.ndarray:
    """``v >> 1`` (exact where ``v`` is even)."""
    hi, lo = l[:, 0], l[:, 1]
    return np.column_stack([hi >> 1, (lo >> 1) | ((hi & 1) << (_LIMB - 1))])


def _limbs_shr(hi: np.ndarray, lo: np.ndarray, k) -> np.ndarray:
    """``v >> k`` (floor) as int64 of limbs ``hi, lo`` for ``0 <= k <= 32`` (an int or an array),
    where the result is below 2^62."""
    return (hi << (_LIMB - k)) + (lo >> k)


def _limbs_float(l: np.ndarray, exp: int) -> np.ndarray:
    """``v·2^exp`` as floats, rounded as ``float(v)`` rounds (``hi·2^32`` and ``lo`` are exact floats:
    their one sum is the correctly rounded ``v``), then scaled as :func:`_to_float` scales."""
    return np.ldexp(np.ldexp(l[:, 0].astype(np.float64), _LIMB) + l[:, 1].astype(np.float64), exp)


def from_trimesh(mesh, report=None) -> LocalMesh:
    """The start of a local refinement: a checked :class:`~fourtle.io.mesh_read.TriMesh`.

    ``report``: the mesh's :class:`~fourtle.core.mesh_analysis.MeshReport` when there is one (the
    workspace has it): the elements' reduced triples are then its shapes', not computed again."""
    pts = np.asarray(mesh.points, dtype=np.float64)[:, :2]
    ints, exp = grid_objects(pts)  # (vectorized: the same integers as ``grid``)
    # the largest magnitude is the integer of the largest |float| (one grid: n_i = v_i·2^-exp), not
    # four reductions over Python integers
    top = max(abs(int(ints[int(np.argmax(np.abs(pts).ravel()))])), 1) if pts.size else 1
    X, Y = ints[0::2].copy(), ints[1::2].copy()
    if top < _INT64_SAFE:  # (what :func:`_coords` decides)
        X, Y = X.astype(np.int64), Y.astype(np.int64)
    tri = np.ascontiguousarray(mesh.triangles, dtype=np.int64)
    T = tri.shape[0]
    P = _floats(X, Y, exp)
    xy = _Coords([(_to_limbs(X), _to_limbs(Y), exp) if _limbs_for(top) else (X, Y, exp)], top)
    xy.full = (exp, X, Y)
    out = LocalMesh(xy, exp, tri, _longest(X, Y, tri, P), np.zeros(T, np.int8), np.arange(T, dtype=np.int64),
                    P=P)
    if report is not None and report.describes(mesh):
        shapes = report.shapes  # (reduced triples, the same as :func:`_triples_of` makes: SPEC §2)
        out.cache["triples"] = [shapes[s] for s in np.asarray(report.element_shape).tolist()]
        out.cache["distinct"] = len(shapes)
    return out


def _edges(tri: np.ndarray):
    """Unique edges and, per element, the edge id opposite each local vertex."""
    T = tri.shape[0]
    a = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])  # edge opposite vertex 0, 1, 2
    b = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = int(tri.max()) + 1 if T else 1
    key = lo * n + hi
    uniq, inv = np.unique(key, return_inverse=True)
    E = inv.reshape(3, T).T.copy()
    ends = np.column_stack([uniq // n, uniq % n])
    return ends, E


def _edge_elements(E: np.ndarray, n_edges: int) -> np.ndarray:
    """``(n_edges, 2)`` the elements on each edge (−1 where there is none: a boundary edge)."""
    T = E.shape[0]
    flat = E.ravel()
    owner = np.repeat(np.arange(T, dtype=np.int64), 3)
    order = np.argsort(flat, kind="stable")
    fe, fo = flat[order], owner[order]
    out = np.full((n_edges, 2), -1, np.int64)
    first = np.ones(fe.size, bool)
    first[1:] = fe[1:] != fe[:-1]
    out[fe[first], 0] = fo[first]
    second = ~first
    out[fe[second], 1] = fo[second]
    counts = np.bincount(flat, minlength=n_edges)
    if counts.size and counts.max() > 2:
        e = int(np.argmax(counts > 2))
        raise FourtleError(f"The mesh is not a manifold triangulation: an edge is shared by {int(counts[e])} elements.")
    return out


def marked_mask(mesh: LocalMesh, marked) -> np.ndarray:
    """A boolean mask of the elements from element numbers or a mask; a clear error otherwise."""
    T = mesh.n_elements
    m = np.asarray(marked)
    if m.dtype == bool:
        if m.shape != (T,):
            raise FourtleError(f"The marking has {m.size} entries but the mesh has {T} elements.")
        return m.copy()
    m = m.ravel()
    if m.size and not np.issubdtype(m.dtype, np.integer):
        raise FourtleError("The marking is not a list of element numbers.")
    m = m.astype(np.int64)
    bad = (m < 0) | (m >= T)
    if bad.any():
        raise FourtleError(f"The marking names element {int(m[bad][0])}, but the mesh has elements 0 … {T - 1}.")
    out = np.zeros(T, bool)
    out[m] = True
    return out


def _index_dtype(n: int):
    """int32 for the edge structures while every number fits, int64 beyond."""
    return np.int32 if n < (1 << 31) - 1 else np.int64


def adjacency(mesh: LocalMesh):
    """``(E, ends, edge_elems)``: per element the edge opposite each local vertex, each edge's two
    point numbers (the smaller first) and the elements on it (−1: none, a boundary edge).

    Made once (sorting the edges of the whole mesh) and then handed from step to step: a step
    updates them for the elements it cut and the edges it made, in proportion to that work."""
    adj = mesh.cache.get("adjacency")
    if adj is None:
        ends, E = _edges(mesh.triangles)
        ee = _edge_elements(E, ends.shape[0])
        dt = _index_dtype(max(mesh.n_points, ends.shape[0], mesh.n_elements) * 4)
        adj = mesh.cache["adjacency"] = (E.astype(dt), ends.astype(dt), ee.astype(dt))
    return adj


def _distinct(v: np.ndarray, stamp: np.ndarray) -> np.ndarray:
    """The distinct values of ``v`` (each once, in no particular order) without sorting or
    hashing: ``stamp`` is scratch space of the values' range, read only where written."""
    if v.size < 2:
        return v
    i = np.arange(v.size, dtype=stamp.dtype)
    stamp[v] = i
    return v[stamp[v] == i]


def closure(mesh: LocalMesh, mask: np.ndarray, E: np.ndarray, edge_elems: np.ndarray) -> np.ndarray:
    """The edges to bisect, as a mask over the edges: those of the marked elements, closed under
    longest-edge propagation (see :func:`_closure`)."""
    cut, _ = _closure(mesh.longest, np.flatnonzero(mask), E, edge_elems)
    return cut


def _closure(longest: np.ndarray, marked: np.ndarray, E: np.ndarray, edge_elems: np.ndarray):
    """``(cut, ce)``: the edges to bisect as a mask and their numbers; only the propagation
    front is walked (the elements on the newly cut edges, then their longest edges)."""
    cut = np.zeros(edge_elems.shape[0], bool)
    stamp = np.empty(edge_elems.shape[0], np.int64)
    front = _distinct(E[marked].ravel(), stamp)
    cut[front] = True
    found = [front]
    while front.size:
        elems = edge_elems[front].ravel()
        elems = elems[elems >= 0]
        le = E[elems, longest[elems]]
        new = _distinct(le[~cut[le]], stamp)
        cut[new] = True
        found.append(new)
        front = new
    return cut, np.concatenate(found)


def _check_budget(mesh: LocalMesh, elements: int, max_bytes: int | None) -> None:
    """Refuse the step before any of its work when the mesh it makes (``elements``) would not fit
    the memory budget (:func:`limits.check_memory`), saying how far the refinement got."""
    need = limits.local_step_bytes(elements, mesh.xy.top.bit_length() + 1)
    limits.check_memory(need, f"Step {mesh.step + 1} of the local refinement (after {mesh.step} "
                        f"{'step' if mesh.step == 1 else 'steps'}: {mesh.n_elements:,} elements) would make "
                        f"{elements:,} elements and", error=MemoryBudgetError, budget=max_bytes)


class MemoryBudgetError(FourtleError):
    """A local refinement step would need more memory than the budget (nothing was changed)."""


def _longest_exact(xy: _Coords, exp: int, tri: np.ndarray) -> np.ndarray:
    """Local index of the longest edge of each element from the exact coordinates (ties to the
    lowest index)."""
    x0, y0 = xy.gather(tri[:, 0], exp)
    x1, y1 = xy.gather(tri[:, 1], exp)
    x2, y2 = xy.gather(tri[:, 2], exp)

    def sq(ax, ay, bx, by):
        dx, dy = ax - bx, ay - by
        return dx * dx + dy * dy

    e = (sq(x2, y2, x1, y1), sq(x0, y0, x2, y2), sq(x1, y1, x0, y0))
    k = np.zeros(tri.shape[0], np.int8)
    best = e[0]
    for j in (1, 2):
        better = e[j] > best
        k[better] = j
        best = np.where(better, e[j], best)
    return k


def _longest_new(xy: _Coords, exp: int, P: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """The longest edges of new elements: floats where the error bound decides, else exact."""
    if tri.shape[0] == 0:
        return np.empty(0, np.int8)
    k, unsure = _longest_float(P, tri)
    if unsure.any():
        rows = np.flatnonzero(unsure)
        k[rows] = _longest_exact(xy, exp, tri[rows])
    return k


def refine_step(mesh: LocalMesh, marked, *, max_bytes: int | None = None) -> tuple[LocalMesh, dict]:
    """One local refinement step of ``marked`` elements (numbers or a mask); returns the new mesh
    and what happened (``marked``, ``bisected_edges``, ``from_marked``, ``from_propagation``).

    Before any of its work, a step that would need more than ``max_bytes`` (default: the memory
    budget of :mod:`fourtle.core.limits`) raises :class:`MemoryBudgetError` saying how far the
    refinement got.

    The work is in proportion to the elements the step cuts and makes (the closure walks the
    edges from the marked elements; the edges, their elements and the coordinates are updated,
    not rebuilt), plus copies of the per-element arrays (the kept elements keep their order)."""
    with kept_heap(mesh.n_elements):  # a step of millions: glibc reuses its freed temporaries (no fresh pages)
        return _refine_step(mesh, marked, max_bytes)


def _refine_step(mesh: LocalMesh, marked, max_bytes: int | None) -> tuple[LocalMesh, dict]:
    mask = marked_mask(mesh, marked)
    marked_rows = np.flatnonzero(mask)
    if not marked_rows.size:
        raise FourtleError("The marking names no element: nothing to refine.")
    tri = mesh.triangles
    T = tri.shape[0]
    E, ends, ee = adjacency(mesh)
    nE = ends.shape[0]
    cut, ce = _closure(mesh.longest, marked_rows, E, ee)
    near = ee[ce]
    _check_budget(mesh, T + int(np.count_nonzero(near >= 0)), max_bytes)

    # the bisected edges in the order of their point numbers (lo, hi): the midpoints' numbers
    a, b = ends[ce, 0].astype(np.int64), ends[ce, 1].astype(np.int64)
    order = np.argsort(a * max(mesh.n_points, 1) + b, kind="stable")
    ce, a, b, near = ce[order], a[order], b[order], near[order]
    K = ce.size
    pos = np.empty(nE, np.int64)  # only read at bisected edges
    pos[ce] = np.arange(K)

    # midpoints, numbered by edge; the grid halves if a midpoint is not on it
    xy, exp = mesh.xy, mesh.exp
    n0 = mesh.n_points
    top = xy.top
    xa, ya = xy.gather(a, exp, limbs=True)
    xb, yb = xy.gather(b, exp, limbs=True)
    if xa.ndim == 2:  # limbs (see _LIMB): the same steps on int64 pairs
        sx, sy = _limbs_sum(xa, xb), _limbs_sum(ya, yb)
        if K and np.any(_limbs_odd(sx) | _limbs_odd(sy)):
            exp, top = exp - 1, top * 2
            mx, my = sx, sy
        else:
            mx, my = _limbs_half(sx), _limbs_half(sy)
        new_P = np.column_stack([_limbs_float(mx, exp), _limbs_float(my, exp)])
        if not _limbs_for(top):  # the grid outgrew the limbs: this chunk of Python integers
            mx, my = _from_limbs(mx), _from_limbs(my)
        xy_new = xy.appended(mx, my, exp, top)
    else:
        sx, sy = xa + xb, ya + yb
        if sx.size and np.any((sx | sy) & 1):  # a sum is odd: its midpoint is not on the grid
            exp, top = exp - 1, top * 2
            mx, my = sx, sy
        else:
            mx, my = sx >> 1, sy >> 1  # exact: every sum is even
        tm = _top(mx, my)  # one pass for both the chunk's integer type and the float conversion
        if mx.dtype == object and tm < _INT64_SAFE:
            mx, my = mx.astype(np.int64), my.astype(np.int64)
        elif mx.dtype != object and tm >= _INT64_SAFE:
            mx, my = mx.astype(object), my.astype(object)
        xy_new = xy.appended(mx, my, exp, top)
        if tm.bit_length() < 1000:
            new_P = np.column_stack([np.ldexp(mx.astype(np.float64), exp), np.ldexp(my.astype(np.float64), exp)])
        else:
            new_P = _floats(mx, my, exp)
    Pf = np.concatenate([mesh.points(), new_P])  # old points keep their values
    mid_of = n0 + np.arange(K)  # midpoint of the k-th bisected edge

    # the elements cut: those on a bisected edge, in their order; rotated so that vertex 0 is
    # opposite the longest edge
    keep = np.ones(T + 1, bool)
    keep[near.ravel()] = False  # −1 (no element) lands on the spare last entry
    keep = keep[:T]
    s = np.flatnonzero(~keep)
    S = s.size
    L = mesh.longest[s].astype(np.int64)
    L1, L2 = (L + 1) % 3, (L + 2) % 3
    A, B, C = tri[s, L], tri[s, L1], tri[s, L2]
    eBC, eCA, eAB = E[s, L].astype(np.int64), E[s, L1].astype(np.int64), E[s, L2].astype(np.int64)
    if not cut[eBC].all():  # the closure guarantees this never happens
        raise AssertionError("an element has a bisected edge but not its longest one")
    has_ab, has_ca = cut[eAB], cut[eCA]
    m_bc = mid_of[pos[eBC]]
    n_ab = np.where(has_ab, mid_of[pos[eAB] * has_ab], -1)
    n_ca = np.where(has_ca, mid_of[pos[eCA] * has_ca], -1)
    two = ~has_ab & ~has_ca
    ab = has_ab & ~has_ca
    ca = ~has_ab & has_ca
    four = has_ab & has_ca

    # edge numbers: a bisected edge (lo, hi) keeps its number for its half (lo, m) and its half
    # (m, hi) is new; then per cut element the edge A m_bc, then n_ab m_bc, then m_bc n_ca
    hi_id = nE + np.arange(K)

    def half(e, v):
        p = pos[e * 1]
        return np.where(ends[e, 0] == v, e, hi_id[np.where(cut[e], p, 0)])

    base = nE + K
    i_am = base + np.arange(S)
    w_ab = np.flatnonzero(has_ab)
    w_ca = np.flatnonzero(has_ca)
    i_nab = np.full(S, -1, np.int64)
    i_nab[w_ab] = base + S + np.arange(w_ab.size)
    i_nca = np.full(S, -1, np.int64)
    i_nca[w_ca] = base + S + w_ab.size + np.arange(w_ca.size)
    hBC_B, hBC_C = half(eBC, B), half(eBC, C)
    hAB_A, hAB_B = half(eAB, A), half(eAB, B)
    hCA_A, hCA_C = half(eCA, A), half(eCA, C)

    kept_rows = np.flatnonzero(keep)
    n_keep = kept_rows.size
    faces, edges, parents = [], [], []

    def add(sel, *fs):
        r = np.flatnonzero(sel)
        for f, e in fs:
            faces.append([v[r] for v in f])
            edges.append([v[r] for v in e])
            parents.append(s[r])

    add(two, ((A, B, m_bc), (hBC_B, i_am, eAB)), ((A, m_bc, C), (hBC_C, eCA, i_am)))
    add(ab, ((A, n_ab, m_bc), (i_nab, i_am, hAB_A)), ((n_ab, B, m_bc), (hBC_B, i_nab, hAB_B)),
        ((A, m_bc, C), (hBC_C, eCA, i_am)))
    add(ca, ((A, B, m_bc), (hBC_B, i_am, eAB)), ((A, m_bc, n_ca), (i_nca, hCA_A, i_am)),
        ((n_ca, m_bc, C), (hBC_C, hCA_C, i_nca)))
    add(four, ((A, n_ab, m_bc), (i_nab, i_am, hAB_A)), ((n_ab, B, m_bc), (hBC_B, i_nab, hAB_B)),
        ((A, m_bc, n_ca), (i_nca, hCA_A, i_am)), ((n_ca, m_bc, C), (hBC_C, hCA_C, i_nca)))
    sizes = [p.size for p in parents]
    T_new = n_keep + sum(sizes)
    nE_new = base + S + w_ab.size + w_ca.size
    dt = _index_dtype(max(T_new, nE_new, n0 + K) * 4)

    def stacked(blocks, kept, dtype):
        """``(T_new, 3)``: the kept elements' rows, then each block's columns (one write each)."""
        out = np.empty((T_new, 3), dtype)
        out[:n_keep] = kept
        j = n_keep
        for cols, size in zip(blocks, sizes):
            for c in range(3):
                out[j:j + size, c] = cols[c]
            j += size
        return out

    new_tri = stacked(faces, tri[keep], np.int64)
    parent = np.empty(T_new, np.int64)
    parent[:n_keep] = kept_rows
    if parents:
        parent[n_keep:] = np.concatenate(parents)
    origin = np.empty(T_new, np.int8)
    origin[:n_keep] = KEPT
    origin[n_keep:] = np.where(mask[parent[n_keep:]], MARKED, PROPAGATED)
    longest = np.empty(T_new, np.int8)
    longest[:n_keep] = mesh.longest[keep]
    longest[n_keep:] = _longest_new(xy_new, exp, Pf, new_tri[n_keep:])

    # the edge structures of the new mesh
    E_new = stacked(edges, E[keep], dt)
    child_E = E_new[n_keep:]
    ends_new = np.empty((nE_new, 2), dt)
    ends_new[:nE] = ends
    ends_new[ce, 1] = mid_of           # (lo, m) keeps the number
    ends_new[nE:base, 0] = b           # (hi, m): hi < m, every midpoint is a new point
    ends_new[nE:base, 1] = mid_of
    ends_new[base:base + S, 0] = A
    ends_new[base:base + S, 1] = m_bc
    j = base + S
    ends_new[j:j + w_ab.size, 0] = np.minimum(n_ab[w_ab], m_bc[w_ab])
    ends_new[j:j + w_ab.size, 1] = np.maximum(n_ab[w_ab], m_bc[w_ab])
    j += w_ab.size
    ends_new[j:, 0] = np.minimum(n_ca[w_ca], m_bc[w_ca])
    ends_new[j:, 1] = np.maximum(n_ca[w_ca], m_bc[w_ca])
    renum = np.empty(T + 1, dt)  # old element → new (−1: cut); renum[-1] = −1 keeps "none"
    renum[:T] = np.cumsum(keep, dtype=dt)
    renum[:T] -= 1
    renum[s] = -1
    renum[T] = -1
    ee_new = np.empty((nE_new, 2), dt)
    np.take(renum, ee, out=ee_new[:nE])
    ee_new[nE:] = -1
    # each new element on its three edges: an edge has at most two of them
    pe = child_E.ravel()
    pc = np.repeat(np.arange(n_keep, T_new, dtype=np.int64), 3)
    last = np.empty(nE_new, np.int64)  # only read where written
    idx = np.arange(pe.size)
    last[pe] = idx
    partner = last[pe]
    first = partner != idx  # the loser of two on the same edge; its partner is the winner
    e2 = pe[first]
    ee_new[e2, 0] = pc[first]
    ee_new[e2, 1] = pc[partner[first]]
    single = ~first
    single[partner[first]] = False
    e1 = pe[single]
    slot = (ee_new[e1, 0] != -1).astype(np.int64)
    ee_new[e1, slot] = pc[single]

    out = LocalMesh(xy_new, exp, new_tri, longest, origin, parent, mesh.step + 1, P=Pf,
                    bisected=np.column_stack([a, b, mid_of]).astype(np.int64))
    out.cache["adjacency"] = (E_new, ends_new, ee_new)
    if mesh.cache.get("triples") is not None:  # kept elements keep their triples, computed when asked
        out.cache["triples_from"] = (mesh, kept_rows, n_keep)
    if mesh.cache.get("smallest_deg") is not None:  # and their smallest angles
        out.cache["smallest_from"] = (mesh.cache["smallest_deg"], kept_rows, n_keep)
    n_marked = int(marked_rows.size)
    n_from_marked = int(np.count_nonzero(origin[n_keep:] == MARKED))
    info = {"marked": n_marked, "bisected_edges": int(K), "kept": n_keep,
            "cut_by_propagation": int(S - n_marked),
            "from_marked": n_from_marked, "from_propagation": int(T_new - n_keep - n_from_marked)}
    return out, info


#: elements per numpy call on object arrays of Python integers: such a call holds the interpreter
#: lock all along, so a worker thread doing it in one call freezes the window for seconds at 1 M
#: elements; in blocks of this size the other threads run between them (each block ~10-30 ms)
OBJ_CHUNK = 16384


def _triples_of(X, Y, tri) -> list:
    """Reduced sorted exact squared edges of the elements ``tri`` (vectorized on the integers,
    in blocks of :data:`OBJ_CHUNK` elements when the integers are Python objects)."""
    n = tri.shape[0]
    if n > OBJ_CHUNK and X.dtype == object:
        out = []
        for s in range(0, n, OBJ_CHUNK):
            out += _triples_block(X, Y, tri[s:s + OBJ_CHUNK])
        return out
    return _triples_block(X, Y, tri)


def _triples_block(X, Y, tri) -> list:
    if tri.shape[0] == 0:
        return []
    e = _squared_edges(X, Y, tri)
    p, q, r = e[:, 0], e[:, 1], e[:, 2]
    hi, lo = np.maximum(p, q), np.minimum(p, q)  # a sorting network: a >= b >= c
    a, m = np.maximum(hi, r), np.minimum(hi, r)
    b, c = np.maximum(lo, m), np.minimum(lo, m)
    g = np.gcd(np.gcd(a, b), c)
    return list(zip((a // g).tolist(), (b // g).tolist(), (c // g).tolist()))


def reduced_triples(mesh: LocalMesh) -> list:
    """Each element's reduced sorted exact squared edges (SPEC §2), computed once per mesh: the
    elements a step kept have their triples from the mesh before it."""
    t = mesh.cache.get("triples")
    if t is None:
        src = mesh.cache.pop("triples_from", None)
        if src is not None:
            before, kept, n_keep = src
            old = reduced_triples(before)
            t = [old[i] for i in kept.tolist()] + _triples_of(mesh.X, mesh.Y, mesh.triangles[n_keep:])
        else:
            t = _triples_of(mesh.X, mesh.Y, mesh.triangles)
        mesh.cache["triples"] = t
    return t


def unit_points(mesh: LocalMesh) -> tuple[np.ndarray, int]:
    """``(U, e)``: the points as ``U · 2^e`` with ``max |U|`` in ``[0.5, 1)``, from the integer grid.

    Float work on these neither overflows (a mesh at 1e300) nor loses digits to subnormals (a
    mesh at 1e-320: its points rounded to floats coincide), and a mesh scaled by ``2^k`` has the
    same ``U`` (its grid holds the same integers) and ``e + k``."""
    if mesh.xy.limbs and mesh.n_points:  # the same integers v >> k from the limbs, in int64 passes
        bits = mesh.xy.top.bit_length()  # (the grid's largest magnitude, kept exactly by each step)
        k = max(0, bits - 62)  # ≤ 22: the limbs are below 2^84
        lx, ly = mesh.xy.gather(np.arange(mesh.n_points), mesh.exp, limbs=True)
        U = np.column_stack([np.ldexp(_limbs_shr(l[:, 0], l[:, 1], k).astype(np.float64), k - bits)
                             for l in (lx, ly)])
        return U, mesh.exp + bits
    X, Y = mesh.X, mesh.Y
    if X.size == 0:
        return np.zeros((0, 2)), 0
    top = max(abs(int(X.max())), abs(int(X.min())), abs(int(Y.max())), abs(int(Y.min())), 1)
    bits = top.bit_length()
    k = max(0, bits - 62)  # keep 62 bits: int64 then float, rounded once
    if k or X.dtype == object:
        X = np.array([v >> k for v in X.tolist()], dtype=np.int64)
        Y = np.array([v >> k for v in Y.tolist()], dtype=np.int64)
    U = np.column_stack([np.ldexp(X.astype(np.float64), k - bits), np.ldexp(Y.astype(np.float64), k - bits)])
    return U, mesh.exp + bits


def _edge_vectors(X, Y, tri) -> np.ndarray:
    """``(T, 3, 2)`` float edge vectors (opposite vertex 0, 1, 2) from the exact integer
    differences, each element's scaled by its own power of two (angles do not change): finite and
    the same for a mesh scaled by any power of two."""
    n = tri.shape[0]
    if X.dtype == object and n > OBJ_CHUNK:  # per element: in blocks, other threads run between
        return np.concatenate([_edge_vectors(X, Y, tri[s:s + OBJ_CHUNK]) for s in range(0, n, OBJ_CHUNK)])
    i = (tri[:, [2, 0, 1]], tri[:, [1, 2, 0]])
    dx, dy = X[i[0]] - X[i[1]], Y[i[0]] - Y[i[1]]
    if dx.dtype != object:  # |d| < 2^31: exact in floats, squares exact below 2^53
        return np.stack([dx, dy], axis=2).astype(np.float64)
    d = np.stack([dx, dy], axis=2)
    bits = np.frompyfunc(lambda v: abs(v).bit_length(), 1, 1)(d).max(axis=(1, 2)).astype(np.int64)
    shift = np.maximum(bits - 60, 0)
    return (d >> shift.astype(object)[:, None, None]).astype(np.float64)


def _edge_vectors_limbs(xy: _Coords, exp: int, tri: np.ndarray) -> np.ndarray:
    """:func:`_edge_vectors` of coordinates kept as limbs, in int64 passes, the same floats: each
    exact difference as limbs, its magnitude's bit length, the element's shift to 60 bits and the
    floor shift ``d >> shift`` (|result| < 2^60, rounded to a float once as ``float()`` rounds)."""
    n = tri.shape[0]
    if n > LONGEST_BLOCK:  # the temporaries of a block in the cache
        return np.concatenate([_edge_vectors_limbs(xy, exp, tri[s:s + LONGEST_BLOCK])
                               for s in range(0, n, LONGEST_BLOCK)])
    lx, ly = xy.gather(tri.ravel(), exp, limbs=True)
    hi = np.empty((n, 3, 2), np.int64)
    lo = np.empty((n, 3, 2), np.int64)
    for c, l in enumerate((lx.reshape(n, 3, 2), ly.reshape(n, 3, 2))):
        a, b = l[:, [2, 0, 1]], l[:, [1, 2, 0]]  # the edge opposite vertex j runs from a[:, j] to ... b[:, j]
        dl = a[..., 1] - b[..., 1]
        dh = a[..., 0] - b[..., 0]
        borrow = dl < 0
        dl[borrow] += 1 << _LIMB
        dh -= borrow
        hi[..., c], lo[..., c] = dh, dl
    # |d|'s bit length where it can pass 60 (the high limb of |d|: -hi - 1 when d < 0 has a low limb);
    # below 2^32 it is taken as 32: no shift either way
    ahi = np.where(hi < 0, -hi - (lo > 0), hi)
    bits = np.frexp(ahi.astype(np.float64))[1] + _LIMB  # exact: |hi| < 2^53
    # |d| < 2^85 (coordinates below 2^84): shift ≤ 25
    shift = np.maximum(bits.max(axis=(1, 2)) - 60, 0)[:, None, None]
    return _limbs_shr(hi, lo, shift).astype(np.float64)


def smallest_angles_deg(mesh: LocalMesh) -> np.ndarray:
    """Each element's smallest angle in degrees, for showing: ``atan2(|u × v|, u · v)`` of the two
    edges at the vertex opposite the shortest edge, from the exact integer edge vectors rounded
    once per element (:func:`_edge_vectors`): scale-invariant, never overflowing.  The elements a
    step kept have their angles from the mesh before it, when it had them."""
    a = mesh.cache.get("smallest_deg")
    if a is not None:
        return a
    src = mesh.cache.pop("smallest_from", None)
    if src is not None:
        before, kept, n_keep = src
        a = np.empty(mesh.n_elements)
        a[:n_keep] = before[kept]
        a[n_keep:] = _smallest_angles(mesh, mesh.triangles[n_keep:])
    else:
        a = _smallest_angles(mesh, mesh.triangles)
    mesh.cache["smallest_deg"] = a
    return a


def _smallest_angles(mesh: LocalMesh, tri: np.ndarray) -> np.ndarray:
    if mesh.xy.limbs:
        d = _edge_vectors_limbs(mesh.xy, mesh.exp, tri)
    else:
        d = _edge_vectors(mesh.X, mesh.Y, tri)  # d[:, j] is the edge opposite vertex j
    k = np.argmin((d * d).sum(axis=2), axis=1)
    rows = np.arange(d.shape[0])
    # the apex is vertex k: its edges are those opposite k + 2 and k + 1 (reversed)
    u = d[rows, (k + 2) % 3]    # from vertex k to vertex k + 1
    v = -d[rows, (k + 1) % 3]   # from vertex k to vertex k + 2
    cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    dot = (u * v).sum(axis=1)
    return np.degrees(np.arctan2(cross, dot))


def stats(mesh: LocalMesh, info: dict | None = None) -> StepStats:
    """The statistics of a mesh after a step (or of the initial mesh without ``info``)."""
    info = info or {}
    ang = smallest_angles_deg(mesh)
    return StepStats(step=mesh.step, elements=mesh.n_elements, points=mesh.n_points,
                     marked=info.get("marked", 0), kept=info.get("kept", mesh.n_elements),
                     cut_by_propagation=info.get("cut_by_propagation", 0),
                     bisected_edges=info.get("bisected_edges", 0),
                     from_marked=info.get("from_marked", 0), from_propagation=info.get("from_propagation", 0),
                     smallest_angle_deg=float(ang.min()) if ang.size else math.nan,
                     distinct_shapes=_distinct_shapes(mesh))


def _distinct_shapes(mesh: LocalMesh) -> int:
    """How many distinct shapes the elements have (the report's count when it gave the triples)."""
    n = mesh.cache.get("distinct")
    if n is None:
        n = mesh.cache["distinct"] = _distinct_count(reduced_triples(mesh))
    return n


def _distinct_count(triples: list) -> int:
    """``len(set(triples))``, the set filled in blocks of :data:`OBJ_CHUNK` (one ``set()`` of a
    million tuples of Python ints holds the interpreter lock ~0.35 s: a worker froze the window)."""
    seen: set = set()
    for s in range(0, len(triples), OBJ_CHUNK):
        seen.update(triples[s:s + OBJ_CHUNK])
    return len(seen)

