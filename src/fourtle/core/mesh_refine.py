"""Uniform 4T-LE refinement of a whole triangulation to level ``L`` (issue 10, part 4).

Every element is refined as :func:`fourtle.core.mesh.refine` refines one triangle: its level-``L``
faces are triangles of the element's barycentric grid with denominator ``n = 2^L``, found by the
same descent (faces in role order ``(P, Q, X)``, middle children ordered by the exact per-class
roles of :func:`fourtle.core.mesh.child_roles`), here vectorized over all elements at once.

Points are numbered **combinatorially**, never by comparing floats, so the mesh is conforming and
holds no duplicate points:

* ``0 … V-1``: the mesh's own points;
* then ``n - 1`` points on every edge of the input mesh (edges numbered once from the sorted pairs
  of point numbers, points counted from the edge's lower-numbered end), so the two elements that
  share an edge share its points;
* then the ``(n-1)(n-2)/2`` grid points inside every element.

Which edge of an element is longest is decided exactly: from the float squared lengths where an
error bound proves the comparison (a few ulps against a margin of ``1e-14``), else from the exact
integer squared edges of the element's vertices on the mesh's dyadic grid (SPEC §2).  Roles of
the children come from the exact orbit triples by the rule of :func:`fourtle.core.exact.roles`
(tested equal to ``child_roles`` for every shape); no length is recomputed in floats.

Coordinates: a refined point is the convex combination ``(1-s-t)·v0 + s·v1 + t·v2`` of its
element's vertices (``s, t`` dyadic, denominator ``2^L``), evaluated in float64 exactly as
:func:`fourtle.core.mesh.refine` evaluates it, so each element's points are bit for bit those of
the single-triangle refinement.  The exact point is a dyadic rational on the mesh's grid refined
``L`` times; its float is that number rounded to nearest (products and sums each rounded once),
exact whenever it fits in 53 bits (e.g. midpoints of points with a few significant bits).  An
edge point is computed once, from the edge (the same two products an element would form), so
shared points are one point whatever the rounding.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from . import exact, limits
from .errors import LevelTooLargeError, MeshError
from .mesh_analysis import _grid_integers
from .partition import f_arrays

#: peak bytes per output face of :func:`refine_trimesh`, an upper estimate (outputs are 44 B per
#: face: triangles int64, element int64, shape int64, cls int32; points and the last level's
#: temporaries the rest)
BYTES_PER_FACE = 120

#: float comparisons of squared lengths are trusted when they differ by more than this fraction
#: of their sum: the computed squared length ``fl(fl(dx²) + fl(dy²))``, ``dx = fl(x1 - x0)``, is
#: within ``(1 + u)^4 - 1 < 4.001u`` of the exact one (``u = 2^-53``, four roundings, each relative;
#: no underflow or overflow in ``_FLOAT_RANGE``), so a computed difference above ``8u`` times the
#: computed sum (itself within ``u``) exceeds both errors together: its sign is the exact sign
_FLOAT_MARGIN = 8 * 2.0**-53
_FLOAT_RANGE = (1e-290, 1e290)


@dataclass(frozen=True)
class RefinedTriMesh:
    """The uniformly refined mesh.

    ``points (N, 2) float64``; ``triangles (F, 3) int64`` with each face's vertices in its role
    order ``(P, Q, X)`` (``PQ`` the longest edge); ``element (F,) int64`` the row in the input's
    ``mesh.triangles`` of each face's parent element (faces are grouped by element, ``4^level``
    each, in element order); ``cls (F,) int32`` the face's class index in its element's orbit;
    ``shape (F,) int64`` an index into ``shapes``, the distinct reduced squared-edge triples of the
    refined mesh (the input's element shapes first, in the order of ``MeshReport.shapes``);
    ``element_ids (T,)`` the input elements' numbers in their file; ``edges (E, 2)`` the input
    mesh's edges (lower, higher point number, sorted), whose ``2^level - 1`` points are
    ``n_mesh_points + e·(2^level - 1) + k - 1`` counted from the lower end (``k = 1 …``), so a
    boundary segment on edge ``e`` is split along them (:func:`fourtle.core.tags.refine_uniform`).

    ``shape`` and ``shapes`` are made on their first use (from the exact Python-integer triples of
    the elements' orbits): drawing the faces by class (``cls``) never pays for them.
    """

    points: np.ndarray
    triangles: np.ndarray
    element: np.ndarray
    cls: np.ndarray
    level: int
    element_ids: np.ndarray
    edges: np.ndarray | None = None
    n_mesh_points: int = 0
    #: ``() -> (shape, shapes)``, called once, on the first use of either
    shape_tables: object = field(default=None, repr=False, compare=False)

    @property
    def n_faces(self) -> int:
        return int(self.triangles.shape[0])

    def _tables(self):
        t = self.__dict__.get("_shape_cache")
        if t is None:
            t = self.shape_tables()
            object.__setattr__(self, "_shape_cache", t)
        return t

    @property
    def shape(self) -> np.ndarray:
        """``(F,) int64``: each face's index into :attr:`shapes` (made on first use, exactly)."""
        return self._tables()[0]

    @property
    def shapes(self) -> list:
        """The distinct reduced squared-edge triples of the refined mesh (Python integers)."""
        return self._tables()[1]


def estimate_bytes(n_elements: int, level: int) -> int:
    """Peak memory :func:`refine_trimesh` needs for ``n_elements`` elements at ``level``."""
    return BYTES_PER_FACE * n_elements * 4**level


def check_level(n_elements: int, level, max_bytes: int | None = None) -> int:
    """``level`` if a mesh of ``n_elements`` elements may be refined to it, else a clear error."""
    level = limits.check_level(level, "The mesh level", limits.MAX_MESH_LEVEL)
    limit = limits.mesh_memory_budget() if max_bytes is None else limits.check_int(
        max_bytes, "max_bytes", 0, 1 << 62)
    need = estimate_bytes(n_elements, level)
    if need > limit:
        raise LevelTooLargeError(
            f"Refining {limits.plural(n_elements, 'element')} to level {level} makes "
            f"{n_elements * 4**level:,} triangles and needs about {need / 2**20:,.0f} MiB, more than "
            f"the {limit / 2**20:,.0f} MiB allowed; choose a lower level (the mesh report's counts "
            "stay exact at any level)."
        )
    return level


# --------------------------------------------------------------------------- exact roles by table
def _sign(x, y) -> int:
    return (x > y) - (x < y)


def _roles_table() -> np.ndarray:
    """``table[s01_12 + 1, s01_02 + 1, s12_02 + 1]`` = :func:`exact.roles` ``(P, Q, X)`` of a triangle
    whose squared edges ``e01, e12, e02`` compare with those signs (ties broken as exact.roles does)."""
    tab = np.full((3, 3, 3, 3), -1, np.int8)
    for e in itertools.product(range(1, 4), repeat=3):
        s = (_sign(e[0], e[1]), _sign(e[0], e[2]), _sign(e[1], e[2]))
        tab[s[0] + 1, s[1] + 1, s[2] + 1] = exact.roles(*e)
    return tab


_ROLES = _roles_table()


def _signs(x, y) -> np.ndarray:
    return (x > y).astype(np.int8) - (x < y).astype(np.int8)


# --------------------------------------------------------------------------- the classes of level L
@dataclass
class _Classes:
    """Every (element shape, class j) a level-``L`` refinement meets, numbered ``g``."""

    first: np.ndarray  # (S,) g of class 0 of each element shape
    j: np.ndarray  # (G,) class index in its orbit
    nxt: np.ndarray  # (G,) g of the class of the middle children
    ra: np.ndarray  # (G, 3) roles of the child (M, X, A)
    rb: np.ndarray  # (G, 3) roles of the child (M, X, B)
    shape: np.ndarray  # (G,) index into shapes
    shapes: list


def _heads(t0s: list, level: int):
    """Per step ``j`` (``0 … level``): the shapes that have a class ``j``, its triple as three
    object arrays, and for ``j < level`` the index of the class after it (``next_index``).

    The orbits of all shapes at once, stepped by :func:`.partition.f_arrays` and cut at
    ``level``: a vectorized fast path of :func:`.orbit.orbit_triples` (benchmarks/
    bench_kernel_paths.py; tests/core/test_kernel_paths.py checks it against the kernel)."""
    S = len(t0s)
    A, B, C = _obj_columns(t0s)
    idx = np.arange(S, dtype=np.int64)
    hist = [(A, B, C)]  # hist[i]: class i of the shapes in idx (kept aligned with idx)
    steps = []
    for j in range(level + 1):
        if j == level:
            steps.append((idx, hist[j], None))
            break
        na, nb, nc = f_arrays(*hist[j])
        nx = np.full(idx.size, j + 1, np.int64)
        closed = np.zeros(idx.size, bool)
        for i in range(j + 1):
            pa, pb, pc = hist[i]
            eq = (na == pa) & (nb == pb) & (nc == pc) & ~closed
            nx[eq] = i
            closed |= eq
        steps.append((idx, hist[j], nx))
        keep = ~closed
        idx = idx[keep]
        hist = [tuple(x[keep] for x in h) for h in hist] + [(na[keep], nb[keep], nc[keep])]
    return steps


def _obj_columns(triples: list):
    if not triples:
        e = np.empty(0, object)
        return e, e.copy(), e.copy()
    arr = np.empty((len(triples), 3), object)
    arr[:] = triples
    return arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy()


def _classes(t0s: list, level: int) -> _Classes:
    S = len(t0s)
    steps = _heads(t0s, level)
    count = np.zeros(S, np.int64)
    for idx, *_ in steps:
        count[idx] += 1
    first = np.zeros(S, np.int64)
    np.cumsum(count[:-1], out=first[1:])
    G = int(count.sum())
    j_of = np.empty(G, np.int32)
    nxt = np.full(G, -1, np.int32)
    ra = np.zeros((G, 3), np.intp)
    rb = np.zeros((G, 3), np.intp)
    shape = np.empty(G, np.int64)
    index = dict.fromkeys(t0s)
    for s, t in enumerate(index):
        index[t] = s
    for j, (idx, (a, b, c), nx) in enumerate(steps):
        g = first[idx] + j
        j_of[g] = j
        if j == 0:
            shape[g] = idx
        else:  # dicts keep insertion order: the new triples are appended to the shapes
            sd = index.setdefault
            shape[g] = [sd(t, len(index)) for t in zip(a.tolist(), b.tolist(), c.tolist())]
        if nx is None:
            continue
        nxt[g] = first[idx] + nx
        # exact.roles(m, b, c) and exact.roles(m, c, b), m = |MX|² = 2b + 2c - a (child_roles)
        m = 2 * (b + c) - a
        smb, smc, sbc = _signs(m, b), _signs(m, c), _signs(b, c)
        ra[g] = _ROLES[smb + 1, smc + 1, sbc + 1]
        rb[g] = _ROLES[smc + 1, smb + 1, 1 - sbc]
    return _Classes(first, j_of, nxt, ra, rb, shape, list(index))


# --------------------------------------------------------------------------- elements' own roles
def _float_edges(points: np.ndarray, triangles: np.ndarray):
    """``(L, sure)``: ``L (T, 3)`` the float squared edges ``e01, e12, e02`` of every element
    (each within ``4.001u`` of the exact one, see ``_FLOAT_MARGIN``) and ``sure (T,)`` where they are
    in ``_FLOAT_RANGE`` and their order is proved by them."""
    p = points[triangles]  # (T, 3, 2)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):  # such elements are not "sure"
        d01, d12, d02 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 2] - p[:, 0]
        L = np.stack([np.einsum("ij,ij->i", d, d) for d in (d01, d12, d02)], axis=1)  # e01, e12, e02
        sure = np.all((L >= _FLOAT_RANGE[0]) & (L <= _FLOAT_RANGE[1]), axis=1)
        for u, w in ((0, 1), (0, 2), (1, 2)):
            diff = L[:, u] - L[:, w]
            sure &= np.abs(diff) > _FLOAT_MARGIN * (L[:, u] + L[:, w])
    return L, sure


def element_roles(points: np.ndarray, triangles: np.ndarray, edges=None) -> np.ndarray:
    """``(T, 3)`` vertex positions ``(P, Q, X)`` (0, 1, 2 in the element's vertex order) of every
    element, as :meth:`Triangle.roles` gives them for ``Triangle.from_vertices(points[tri])``.
    ``edges``: :func:`_float_edges` of these arrays, when already computed."""
    pairs = ((0, 1), (0, 2), (1, 2))
    L, sure = _float_edges(points, triangles) if edges is None else edges
    signs = np.empty((L.shape[0], 3), np.int8)
    with np.errstate(invalid="ignore"):
        for k, (u, w) in enumerate(pairs):
            signs[:, k] = np.sign(L[:, u] - L[:, w])
    unsure = np.flatnonzero(~sure)
    if unsure.size:
        sub = triangles[unsure]
        used, inv = np.unique(sub, return_inverse=True)
        ints = _grid_integers(points[used])
        X = np.array(ints[0::2], dtype=object)[inv.reshape(sub.shape)]
        Y = np.array(ints[1::2], dtype=object)[inv.reshape(sub.shape)]

        def sq(i, k):
            dx, dy = X[:, k] - X[:, i], Y[:, k] - Y[:, i]
            return dx * dx + dy * dy

        E = (sq(0, 1), sq(1, 2), sq(0, 2))
        for k, (u, w) in enumerate(pairs):
            signs[unsure, k] = _signs(E[u], E[w])
    return _ROLES[signs[:, 0] + 1, signs[:, 1] + 1, signs[:, 2] + 1].astype(np.int64)


# --------------------------------------------------------------------------- classes per element, by floats
# The classes an element meets to level L (the orbit of its triple cut at L, the roles of the middle
# children, where the orbit closes) depend only on the signs of differences of the orbit's squared
# edges (all of one element scaled alike), so they are found per element, exactly, without Python
# integers.  Every value is an integer on the element's own dyadic grid (unit 2^e0, the smallest
# unit of its six coordinates), known by
# * a float ``v`` in natural units with an error bound ``e`` (tracked through ``d = 2(b + c) - a``);
# * its residues modulo 2^64 (uint64, wrapping) and modulo the prime p (int64), exact, computed
#   from the float coordinates' integer mantissas.
# A sign is the float difference's where that exceeds the two error bounds; else, where the floats
# bound the difference below 2^93 grid units (M/2, M = 2^64·p > 2^94), it is read exactly off the
# difference's residue modulo M (Garner: r0 + 2^64·k, symmetric about 0).  Elements where neither
# applies (huge grids, floats out of range) are "unsure" and take the exact path in Python integers.
_P = 2147483647  # the prime 2^31 - 1: products of two residues fit in int64
_INV64 = pow(2**64, -1, _P)
_HALF = (_P - 1) // 2
_MOD_LOG2 = 93
_U = 2.0**-53
_POW2: dict = {}


def _pow2_mod(kmax: int) -> np.ndarray:
    tab = _POW2.get("tab")
    if tab is None or tab.size <= kmax:
        n = max(kmax + 1, 2400)
        tab = np.empty(n, np.int64)
        v = 1
        for k in range(n):
            tab[k] = v
            v = (v * 2) % _P
        _POW2["tab"] = tab
    return tab


def _residue_edges(points: np.ndarray, triangles: np.ndarray, L_sq=None, level: int = 0):
    """``(R0, R1, e0)``: per element its squared edges ``e01, e12, e02`` on its own dyadic grid
    (unit ``2^e0``) modulo 2^64 (``R0 (T, 3)`` uint64) and modulo p (``R1 (T, 3)`` int64).

    With the float squared edges ``L_sq``: the residues modulo p only of the elements whose
    values in grid units are so large that the floats' bound on a difference at ``level`` may
    reach 2^62 (``R1`` is -1 for the others: their differences are read modulo 2^64 alone)."""
    c = points[triangles]  # (T, 3, 2)
    fr, ex = np.frexp(c)
    m = (fr * 2.0**53).astype(np.int64)  # exact: c = m·2^(ex - 53)
    q = ex.astype(np.int64)
    q[m == 0] = 1 << 20
    e0 = q.reshape(q.shape[0], 6).min(axis=1)
    k = q - e0[:, None, None]
    k[m == 0] = 0
    r64 = np.where(k < 64, m.view(np.uint64) << np.minimum(k, 63).astype(np.uint64), np.uint64(0))
    T = c.shape[0]
    R0 = np.empty((T, 3), np.uint64)
    for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
        dx, dy = r64[:, w, 0] - r64[:, u, 0], r64[:, w, 1] - r64[:, u, 1]
        R0[:, col] = dx * dx + dy * dy  # wrapping: exact modulo 2^64
    if L_sq is None:
        big = np.arange(T)
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            top = np.ldexp(L_sq.max(axis=1), -2 * (e0 - 53)) * (5.0**level * 2.0**-45)
        big = np.flatnonzero(~(top < 2.0**61))
    R1 = np.full((T, 3), -1, np.int64)
    if big.size:
        mb, kb = m[big], k[big]
        tab = _pow2_mod(int(kb.max()))
        rp = np.mod(mb, _P) * tab[kb] % _P
        for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
            dx, dy = rp[:, w, 0] - rp[:, u, 0], rp[:, w, 1] - rp[:, u, 1]  # in (-p, p): squares < 2^62
            R1[big, col] = (dx * dx % _P + dy * dy % _P) % _P
    return R0, R1, e0 - 53


class _Vals:
    """Exact integers known by a float ``v``, an error bound ``e`` (``|v - exact| <= e``, natural
    units) and residues ``r0`` (mod 2^64), ``r1`` (mod p); arrays of one shape."""

    __slots__ = ("v", "e", "r0", "r1")

    def __init__(self, v, e, r0, r1):
        self.v, self.e, self.r0, self.r1 = v, e, r0, r1

    def take(self, sel):
        if self.r0 is None:
            return _Vals(self.v[sel], self.e[sel], None, None)
        return _Vals(self.v[sel], self.e[sel], self.r0[sel], self.r1[sel])


@np.errstate(all="ignore")
def _compare(x: _Vals, y: _Vals, scale):
    """``(sign, unsure)``: the exact sign of ``x - y`` where it is proved (``unsure`` False)."""
    diff = x.v - y.v
    ad = np.abs(diff)
    err = (x.e + y.e) * (1 + 4 * _U)
    by_float = ad * (1 - 2 * _U) > err
    sign = np.where(by_float, np.sign(diff), 0).astype(np.int8)
    if x.r0 is None:  # floats only
        return sign, ~by_float
    unsure = np.zeros(diff.shape, bool)
    i = np.flatnonzero(~by_float)
    if i.size:
        # |x - y| <= ad(1 + 2u) + err natural units, times 2^scale grid units
        bound = np.ldexp((ad[i] * (1 + 2 * _U) + err[i]) * (1 + 4 * _U), scale[i])
        r0 = x.r0[i] - y.r0[i]
        # below 2^62 grid units the difference is its residue mod 2^64 read as a signed integer
        small = bound < 2.0**62  # False for nan too
        s = np.sign(r0.view(np.int64)).astype(np.int8)
        # else, with residues mod p (-1: not computed), up to M/2 > 2^93 by Garner
        r1x, r1y = x.r1[i], y.r1[i]
        ok = small | ((bound < 2.0**_MOD_LOG2) & (r1x >= 0) & (r1y >= 0))
        g = np.flatnonzero(ok & ~small)
        if g.size:
            r0g, r1 = r0[g], (r1x[g] - r1y[g]) % _P
            k = (r1 - (r0g % np.uint64(_P)).astype(np.int64)) % _P * _INV64 % _P  # x - y ≡ r0 + 2^64·k (mod M)
            neg = (k > _HALF) | ((k == _HALF) & (r0g >= np.uint64(1 << 63)))
            s[g] = np.where((r0g == 0) & (k == 0), 0, np.where(neg, -1, 1))
        sign[i[ok]] = s[ok]
        unsure[i[~ok]] = True
    return sign, unsure


def _in_range(L_sq) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.all((L_sq >= _FLOAT_RANGE[0]) & (L_sq <= _FLOAT_RANGE[1]), axis=1)


def _edge_vals(L_sq, R0, R1):
    with np.errstate(over="ignore", invalid="ignore"):
        return [_Vals(L_sq[:, k], L_sq[:, k] * (4.01 * _U), None if R0 is None else R0[:, k],
                      None if R1 is None else R1[:, k]) for k in range(3)]


def _roles_by_residues(points, triangles, L_sq, res, exact: bool = True):
    """:func:`element_roles` from the float squared edges and the residues (``res`` None: floats
    only): every comparison proved by floats or residues; the unproved elements (``unsure``, if
    any) by the exact integers, or with ``exact`` False left to the caller (their roles unknown)."""
    R0, R1, e0 = (None, None, np.zeros(L_sq.shape[0], np.int64)) if res is None else res
    E = _edge_vals(L_sq, R0, R1)
    scale = -2 * e0
    signs = np.empty((L_sq.shape[0], 3), np.int8)
    unsure = ~_in_range(L_sq)
    for k, (u, w) in enumerate(((0, 1), (0, 2), (1, 2))):
        sg, un = _compare(E[u], E[w], scale)
        signs[:, k] = sg
        unsure |= un
    roles = _ROLES[signs[:, 0] + 1, signs[:, 1] + 1, signs[:, 2] + 1].astype(np.int64)
    bad = np.flatnonzero(unsure)
    if bad.size and exact:
        roles[bad] = element_roles(points, triangles[bad])
    return roles, unsure


@np.errstate(all="ignore")
def _element_classes(L_sq, res, roles, level: int, unsure=None):
    """Per element: ``count (T,)`` its classes to ``level`` (``min(K, level + 1)``), and for
    ``j < level``: ``nx (T, level)`` the index of the class after class ``j`` (-1 where absent),
    ``ra, rb (T, level, 3)`` the roles of the middle children; and ``unsure (T,)`` the elements
    where the floats and residues did not decide (their rows are to be replaced).  ``res``:
    :func:`_residue_edges`; ``roles``: the exact :func:`element_roles`."""
    T = L_sq.shape[0]
    nx = np.full((T, level), -1, np.int64)
    ra = np.zeros((T, level, 3), np.intp)
    rb = np.zeros((T, level, 3), np.intp)
    count = np.ones(T, np.int64)
    bad = ~_in_range(L_sq) if unsure is None else unsure.copy()
    if level == 0 or T == 0:
        return count, nx, ra, rb, bad
    R0, R1, e0 = (None, None, np.zeros(T, np.int64)) if res is None else res
    scale = -2 * e0
    # the sorted triple (a, b, c) = (|PQ|², |PX|², |QX|²) from the exact roles
    edge_of = np.array([[-1, 0, 2], [0, -1, 1], [2, 1, -1]])
    sel = [edge_of[roles[:, 0], roles[:, 1]], edge_of[roles[:, 0], roles[:, 2]], edge_of[roles[:, 1], roles[:, 2]]]
    cols = np.stack(sel, axis=1)
    v = np.take_along_axis(L_sq, cols, 1)
    e = v * (4.01 * _U)
    if R0 is None:
        tri = [_Vals(v[:, k], e[:, k], None, None) for k in range(3)]
    else:
        r0 = np.take_along_axis(R0, cols, 1)
        r1 = np.take_along_axis(R1, cols, 1)
        tri = [_Vals(v[:, k], e[:, k], r0[:, k], r1[:, k]) for k in range(3)]
    idx = np.arange(T)
    hist = [tri]
    for j in range(level):
        a, b, c = hist[j]
        s = b.v + c.v
        dv = 2 * s - a.v
        de = (2 * (b.e + c.e) + a.e + 2.02 * _U * s + 1.01 * _U * np.abs(dv)) * (1 + 8 * _U)
        if R0 is None:
            d = _Vals(dv, de, None, None)
        else:
            d = _Vals(dv, de, 2 * (b.r0 + c.r0) - a.r0,
                      np.where(a.r1 >= 0, (2 * (b.r1 + c.r1) + (_P - a.r1)) % _P, -1))
        sc = scale[idx]
        smb, u1 = _compare(d, b, sc)
        smc, u2 = _compare(d, c, sc)
        sbc, u3 = _compare(b, c, sc)
        und = u1 | u2 | u3
        le_b, le_c = smb <= 0, smc <= 0

        def pick(cx, x, cy, y, z):  # where(cx, x, where(cy, y, z)) on _Vals
            fs = _Vals.__slots__ if R0 is not None else ("v", "e")
            out = [np.where(cx, getattr(x, f), np.where(cy, getattr(y, f), getattr(z, f))) for f in fs]
            return _Vals(*out, *([None, None] if R0 is None else []))

        na = pick(le_b, b, le_b, d, d)  # f: sorted (b, c, d), as f_arrays gives it
        nb = pick(le_c, c, le_b, d, b)
        nc = pick(le_c, d, le_c, c, c)
        nxt = np.full(idx.size, j + 1, np.int64)
        closed = np.zeros(idx.size, bool)
        for i in range(j + 1):
            # candidates: every entry within the floats' bounds of class i's; then proved equal (or not)
            cand = ~closed
            for x, y in zip((na, nb, nc), hist[i]):
                cand &= np.abs(x.v - y.v) * (1 - 2 * _U) <= (x.e + y.e) * (1 + 4 * _U)
            ci = np.flatnonzero(cand)
            if not ci.size:
                continue
            eq = np.ones(ci.size, bool)
            for x, y in zip((na, nb, nc), hist[i]):
                sg, un = _compare(x.take(ci), y.take(ci), sc[ci])
                und[ci] |= un & eq
                eq &= sg == 0
            hit = ci[eq]
            nxt[hit] = i
            closed[hit] = True
        bad[idx[und]] = True
        nx[idx, j] = nxt
        ra[idx, j] = _ROLES[smb + 1, smc + 1, sbc + 1]
        rb[idx, j] = _ROLES[smc + 1, smb + 1, 1 - sbc]
        keep = ~closed
        count[idx[keep]] += 1
        if j + 1 < level:
            idx = idx[keep]
            hist = [[v.take(keep) for v in h] for h in hist] + [[na.take(keep), nb.take(keep), nc.take(keep)]]
    return count, nx, ra, rb, bad


def _classes_of_elements(count, nx, ra, rb, level: int) -> _Classes:
    """A :class:`_Classes` whose "shapes" are the elements (``shape`` and ``shapes`` left empty)."""
    T = count.size
    first = np.zeros(T, np.int64)
    np.cumsum(count[:-1], out=first[1:])
    G = int(count.sum())
    j_of = np.empty(G, np.int32)
    nxt = np.full(G, -1, np.int32)
    gra = np.zeros((G, 3), np.intp)
    grb = np.zeros((G, 3), np.intp)
    for j in range(level + 1):
        e = np.flatnonzero(count > j)
        g = first[e] + j
        j_of[g] = j
        if j < level:
            nxt[g] = first[e] + nx[e, j]
            gra[g] = ra[e, j]
            grb[g] = rb[e, j]
    return _Classes(first, j_of, nxt, gra, grb, np.empty(0, np.int64), [])


def _per_element_tables(classes: _Classes, element_shape, level: int):
    """``count, nx, ra, rb`` per element (as :func:`_element_classes` gives them) from the exact
    classes of the elements' shapes."""
    S = classes.first.size
    cnt = np.diff(np.append(classes.first, classes.j.size))
    T = element_shape.size
    nx = np.full((T, level), -1, np.int64)
    ra = np.zeros((T, level, 3), np.intp)
    rb = np.zeros((T, level, 3), np.intp)
    f = classes.first[element_shape]
    c = cnt[element_shape]
    for j in range(level):
        e = np.flatnonzero(c > j)
        g = f[e] + j
        ok = classes.nxt[g] >= 0
        e, g = e[ok], g[ok]
        nx[e, j] = classes.nxt[g] - f[e]
        ra[e, j] = classes.ra[g]
        rb[e, j] = classes.rb[g]
    del S
    return c.astype(np.int64), nx, ra, rb


# --------------------------------------------------------------------------- the grid of one element
@dataclass(frozen=True)
class _Grid:
    n: int
    w: int
    ii: np.ndarray  # compact point -> i (weight of v1 times n)
    jj: np.ndarray  # compact point -> j (weight of v2 times n)
    lut: np.ndarray  # grid id i*w + j -> compact point


def _grid(level: int) -> _Grid:
    n = 1 << level
    w = n + 1
    i = np.arange(w, dtype=np.int64)
    ii = np.repeat(i, w - i)
    row_start = i * w - i * (i - 1) // 2
    jj = np.arange(ii.size, dtype=np.int64) - row_start[ii]
    lut = np.zeros(w * w, np.int64)
    lut[ii * w + jj] = np.arange(ii.size)
    return _Grid(n, w, ii, jj, lut)


# --------------------------------------------------------------------------- refinement
#: up to this level faces are made once per topology (see :func:`_topology_keys`), above it per element
_TEMPLATE_LEVEL = 5


def _topology_keys(classes: _Classes, level: int) -> np.ndarray:
    """Per element shape, an integer that fixes, with the element's roles, the faces of its
    level-``level`` refinement on the grid (as :func:`fourtle.core.mesh.topology_key` does):
    per class ``j < level`` the roles of its middle children and the index of their class."""
    S = classes.first.size
    base = 9 * 9 * (level + 2)
    key = np.zeros(S, np.int64)
    count = np.diff(np.append(classes.first, classes.j.size))
    for j in range(level):
        has = count > j
        g = classes.first[has] + j
        split = classes.nxt[g] >= 0  # class j is split at some level < level
        g = g[split]
        code = np.zeros(S, np.int64)
        ra, rb = classes.ra[g], classes.rb[g]
        rel = classes.nxt[g] - classes.first[np.flatnonzero(has)[split]]
        code[np.flatnonzero(has)[split]] = 1 + ((ra[:, 0] * 3 + ra[:, 1]) * 9 + rb[:, 0] * 3 + rb[:, 1]) \
            * (level + 2) + rel
        key = key * base + code
    return key


def _element_topology_keys(count, nx, ra, rb, level: int) -> np.ndarray:
    """Per element, an integer that fixes, with its roles, the faces of its level-``level``
    refinement on the grid (:func:`_topology_keys` from the per-element tables)."""
    base = 9 * 9 * (level + 2)
    key = np.zeros(count.size, np.int64)
    for j in range(level):
        code = 1 + ((ra[:, j, 0] * 3 + ra[:, j, 1]) * 9 + rb[:, j, 0] * 3 + rb[:, j, 1]) * (level + 2) + nx[:, j]
        key = key * base + np.where(count > j, code, 0)
    return key


def _descend(P, Q, X, Gc, classes: _Classes, L: int, dt, flat=None):
    """Faces ``(R, 4^L, 3)`` in role order and their classes ``g`` ``(R, 4^L)`` of the level-``L``
    descent of ``R`` triangles given by their grid ids ``P, Q, X`` ``(R, 1)`` and classes ``Gc``.
    Ids ``t·W + v`` stay in their triangle (the mean of two is ``t·W`` + their mean); with
    ``flat`` the last level's ids are looked up in it."""
    R = P.shape[0]
    out = np.empty((R, 4**L, 3), np.int64 if flat is not None else dt)
    for m in range(L):
        last = m == L - 1
        M, A, B = (P + Q) >> 1, (P + X) >> 1, (Q + X) >> 1
        if last and flat is not None:
            P, Q, X, M, A, B = (flat[v] for v in (P, Q, X, M, A, B))
        k = P.shape[1]
        # the middle children (M, X, A) and (M, X, B) in their classes' role order
        c2 = np.take_along_axis(np.stack([M, X, A], axis=-1), classes.ra[Gc], axis=-1)
        c3 = np.take_along_axis(np.stack([M, X, B], axis=-1), classes.rb[Gc], axis=-1)
        if last:
            o = out.reshape(R, k, 4, 3)
            o[:, :, 0, 0], o[:, :, 0, 1], o[:, :, 0, 2] = P, M, A
            o[:, :, 1, 0], o[:, :, 1, 1], o[:, :, 1, 2] = M, Q, B
            o[:, :, 2, :] = c2
            o[:, :, 3, :] = c3
        else:
            new = np.empty((3, R, k, 4), dt)
            new[0, :, :, 0], new[1, :, :, 0], new[2, :, :, 0] = P, M, A
            new[0, :, :, 1], new[1, :, :, 1], new[2, :, :, 1] = M, Q, B
            new[:, :, :, 2] = np.moveaxis(c2, -1, 0)
            new[:, :, :, 3] = np.moveaxis(c3, -1, 0)
            P, Q, X = (c.reshape(R, 4 * k) for c in new)
        Nx = classes.nxt[Gc]
        G2 = np.empty((R, k, 4), np.int32)
        G2[:, :, 0] = G2[:, :, 1] = Gc
        G2[:, :, 2] = G2[:, :, 3] = Nx
        Gc = G2.reshape(R, 4 * k)
    return out, Gc


def refine_trimesh(mesh, level: int, *, report=None, max_bytes: int | None = None) -> RefinedTriMesh:
    """The uniform 4T-LE refinement of every element of ``mesh`` (a checked
    :class:`~fourtle.io.mesh_read.TriMesh`) to ``level``: ``T·4^level`` faces, conforming.

    ``report``: a :class:`~fourtle.core.mesh_analysis.MeshReport` of this mesh, whose distinct
    shapes and element grouping are then reused.  Raises :class:`LevelTooLargeError` before any
    work when the result would not fit in the memory budget.
    """
    tri = np.asarray(mesh.triangles, dtype=np.int64)
    pts = np.asarray(mesh.points, dtype=np.float64)
    T, V = tri.shape[0], pts.shape[0]
    L = check_level(T, level, max_bytes)
    if report is not None:
        if report.n_elements != T:
            raise MeshError(f"The report is of a mesh of {report.n_elements:,} elements, not of this one ({T:,}).")

        def exact_shapes():  # the report's shapes and grouping
            return np.asarray(report.element_shape, np.int64), list(report.shapes)

        def triple_of(e):
            return report.shapes[int(report.element_shape[e])]
    else:
        # a mesh read from float points makes its exact triples when they are first read
        # (io.mesh_read): only the shape numbers and the undecided elements read them here
        lazy = bool(getattr(mesh, "__dict__", {}).get("_triples_from_points"))
        known = [None if lazy else mesh.triples]
        if not lazy and known[0] is None:
            from .mesh_analysis import element_triples

            known[0], degenerate = element_triples(pts, tri)
            if degenerate:
                e, why = degenerate[0]
                raise MeshError(f"Element {int(mesh.element_ids[e]):,} is degenerate: {why}.")

        def triples():
            if known[0] is None:
                known[0] = mesh.triples
            return known[0]

        def exact_shapes():
            index: dict = {}
            es = np.fromiter((index.setdefault(t, len(index)) for t in triples()), np.int64, T)
            return es, list(index)

        def triple_of(e):
            return triples()[e]

    # ---- the classes of every element to level L: by floats and residues, the few undecided
    # elements from their exact triples (the same tables as the per-shape reference _classes)
    L_sq = _float_edges(pts, tri)[0]
    if L <= 1:  # the floats decide nearly every element: residues for the others only
        roles, unsure = _roles_by_residues(pts, tri, L_sq, None, exact=False)
        count, nx, ra, rb, unsure = _element_classes(L_sq, None, roles, L, unsure)
        ok = _in_range(L_sq)
        far = np.flatnonzero(~ok)  # floats out of range: the exact roles (the classes below)
        if far.size:
            roles[far] = element_roles(pts, tri[far])
        u = np.flatnonzero(unsure & ok)
        if u.size:
            res = _residue_edges(pts, tri[u], L_sq[u], L)
            ru, uu = _roles_by_residues(pts, tri[u], L_sq[u], res)
            roles[u] = ru
            count[u], nx[u], ra[u], rb[u], unsure[u] = _element_classes(L_sq[u], res, ru, L, uu)
    else:  # orbits close (equal classes) in most elements: equalities need the residues
        res = _residue_edges(pts, tri, L_sq, L)
        roles, unsure = _roles_by_residues(pts, tri, L_sq, res)
        count, nx, ra, rb, unsure = _element_classes(L_sq, res, roles, L, unsure)
    u = np.flatnonzero(unsure)
    if u.size:
        index = {}
        es = np.fromiter((index.setdefault(triple_of(int(e)), len(index)) for e in u), np.int64, u.size)
        count[u], nx[u], ra[u], rb[u] = _per_element_tables(_classes(list(index), L), es, L)

    g = _grid(L)
    n, w = g.n, g.w
    nP = g.ii.size
    # ---- global numbering of every grid point of every element
    t0, t1, t2 = tri[:, 0], tri[:, 1], tri[:, 2]
    lo = np.concatenate([np.minimum(t0, t1), np.minimum(t0, t2), np.minimum(t1, t2)])
    key = lo * V
    key += np.concatenate([np.maximum(t0, t1), np.maximum(t0, t2), np.maximum(t1, t2)])
    ukey, inv = np.unique(key, return_inverse=True)
    E = ukey.size
    edge_u, edge_w = ukey // V, ukey % V
    eid = inv.reshape(3, T)  # local edges (v0,v1), (v0,v2), (v1,v2)
    frm = (tri[:, 0], tri[:, 0], tri[:, 1])  # fractions are counted from this end
    ii, jj = g.ii, g.jj
    kk = n - ii - jj
    gid = ii * w + jj  # grid id of each compact point
    W = w * w
    # gmap[t, grid id] = the global point; indexed by grid id (entries off the grid never read),
    # so the descent's ids t·W + grid id index it directly
    gmap = np.empty((T, W), np.int64)
    gmap[:, gid[(ii == 0) & (jj == 0)]] = tri[:, [0]]
    gmap[:, gid[ii == n]] = tri[:, [1]]
    gmap[:, gid[jj == n]] = tri[:, [2]]
    for e_loc, (sel, f) in enumerate((((jj == 0) & (ii > 0) & (ii < n), ii),
                                      ((ii == 0) & (jj > 0) & (jj < n), jj),
                                      ((kk == 0) & (ii > 0) & (jj > 0), jj))):
        cols = np.flatnonzero(sel)
        fr = f[cols][None, :]
        flip = (frm[e_loc] != edge_u[eid[e_loc]])[:, None]
        gmap[:, gid[cols]] = V + eid[e_loc][:, None] * (n - 1) + np.where(flip, n - fr, fr) - 1
    inner = np.flatnonzero((ii > 0) & (jj > 0) & (kk > 0))
    nI = inner.size
    base = V + E * (n - 1)
    gmap[:, gid[inner]] = base + np.arange(T, dtype=np.int64)[:, None] * nI + np.arange(nI)[None, :]

    # ---- points
    points = np.empty((base + T * nI, 2), np.float64)
    points[:V] = pts
    if n > 1:
        k = np.arange(1, n, dtype=np.int64)
        s = (k / n)[None, :]
        r = 1.0 - s
        for c in range(2):
            pu, pw = pts[edge_u, c][:, None], pts[edge_w, c][:, None]
            points[V:base, c] = (s * pw + r * pu).ravel()
    if nI:
        si, ti = (ii[inner] / n)[None, :], (jj[inner] / n)[None, :]
        wi = (1.0 - si) - ti
        for c in range(2):
            v0, v1, v2 = (pts[tri[:, q], c][:, None] for q in range(3))
            col = si * v1
            col += ti * v2
            col += wi * v0
            points[base:, c] = col.ravel()

    # ---- descent on the grid ids (faces element-major)
    dt = np.intp  # numpy gathers fastest with intp indices (int32 ones are converted on every gather)
    corner = np.array([0, n * w, n], dt)
    flat = gmap.ravel()
    if L == 0:
        out = tri[np.arange(T)[:, None], roles]
        cls = np.zeros(T, np.int32)
    elif L == 1:
        # one step: P, Q, X the vertices in role order, M, A, B the points of the edges PQ, PX,
        # QX (V + edge number); the faces (P, M, A), (M, Q, B) and the middle children
        # (M, X, A), (M, X, B) in their roles, as the descent makes them
        rows = np.arange(T)
        P, Q, X = (tri[rows, roles[:, k]] for k in range(3))
        loc = np.array([[-1, 0, 1], [0, -1, 2], [1, 2, -1]])  # local vertices -> row of eid
        ends = np.stack([eid[loc[roles[:, u], roles[:, w]], rows] for u, w in ((0, 1), (0, 2), (1, 2))])
        M, A, B = ends + V
        out = np.empty((T, 4, 3), np.int64)
        out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = P, M, A
        out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = M, Q, B
        out[:, 2] = np.take_along_axis(np.stack([M, X, A], axis=1), ra[:, 0], axis=1)
        out[:, 3] = np.take_along_axis(np.stack([M, X, B], axis=1), rb[:, 0], axis=1)
        cls = np.empty((T, 4), np.int32)
        cls[:, :2] = 0
        cls[:, 2:] = nx[:, :1]
        cls = cls.reshape(-1)
    elif L <= _TEMPLATE_LEVEL:
        # elements whose roles and orbit tables agree have the same faces on their grids: descend
        # once per such topology (a few hundred at most), then map every element's copy
        key = _element_topology_keys(count, nx, ra, rb, L) * 27 + (roles @ np.array([9, 3, 1]))
        _, rep, inv = np.unique(key, return_index=True, return_inverse=True)
        classes = _classes_of_elements(count[rep], nx[rep], ra[rep], rb[rep], L)
        tfaces, tG = _descend(*(corner[roles[rep, k]][:, None] for k in range(3)),
                              classes.first.astype(np.int32)[:, None], classes, L, dt)
        tj = classes.j[tG]  # (R, 4^L) class index of each template face
        local = tfaces[inv]
        local += (np.arange(T, dtype=dt) * dt(W))[:, None, None]
        out = flat[local]
        cls = tj[inv].ravel()
    else:
        classes = _classes_of_elements(count, nx, ra, rb, L)
        offset = (np.arange(T, dtype=dt) * dt(W))[:, None]
        out, G = _descend(*(corner[roles[:, k]][:, None] + offset for k in range(3)),
                          classes.first.astype(np.int32)[:, None], classes, L, dt, flat)
        cls = classes.j[G].ravel()

    element = np.empty((T, 4**L), np.int64)
    element[:] = np.arange(T, dtype=np.int64)[:, None]
    element = element.reshape(-1)

    def shape_tables():
        element_shape, t0s = exact_shapes()
        exact = _classes(t0s, L)
        return exact.shape[np.repeat(exact.first[element_shape], 4**L) + cls], exact.shapes

    return RefinedTriMesh(
        points=points, triangles=out.reshape(-1, 3), element=element,
        cls=cls, level=L, element_ids=np.asarray(mesh.element_ids), edges=np.column_stack([edge_u, edge_w]),
        n_mesh_points=V, shape_tables=shape_tables,
    )


def exact_points(mesh, refined: RefinedTriMesh):
    """``(X, Y, exp)``: the refined points exactly, point ``i`` at ``(X[i], Y[i])·2^exp`` with ``X, Y``
    Python integers (object arrays), in ``refined``'s numbering (its float ``points`` are these
    values rounded).  From the input's dyadic grid (SPEC §2) times ``2^level``: a vertex ``n·v``,
    an edge point ``(n-k)·u + k·w``, an inner point ``(n-i-j)·v0 + i·v1 + j·v2``."""
    from .mesh_analysis import grid

    pts = np.asarray(mesh.points, dtype=np.float64)[:, :2]
    tri = np.asarray(mesh.triangles, dtype=np.int64)
    ints, e0 = grid(pts)
    V, T, L = pts.shape[0], tri.shape[0], refined.level
    n = 1 << L
    g = _grid(L)
    inner = np.flatnonzero((g.ii > 0) & (g.jj > 0) & (n - g.ii - g.jj > 0))
    out = []
    for c in range(2):
        v = np.array(ints[c::2], dtype=object)
        parts = [v * n]
        if n > 1 and refined.edges is not None:
            u, w = v[refined.edges[:, 0]], v[refined.edges[:, 1]]
            k = np.arange(1, n, dtype=object)[None, :]
            parts.append(((n - k) * u[:, None] + k * w[:, None]).ravel())
        if inner.size:
            i = g.ii[inner].astype(object)[None, :]
            j = g.jj[inner].astype(object)[None, :]
            v0, v1, v2 = (v[tri[:, q]][:, None] for q in range(3))
            parts.append(((n - i - j) * v0 + i * v1 + j * v2).ravel())
        out.append(np.concatenate(parts) if len(parts) > 1 else parts[0])
    if out[0].shape[0] != refined.points.shape[0]:
        raise ValueError("the refined mesh is not this mesh's refinement")
    return out[0], out[1], e0 - L
