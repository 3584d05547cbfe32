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

import contextlib
import itertools
from dataclasses import dataclass, field

import numpy as np

from . import exact, limits
from .errors import LevelTooLargeError, MeshError
from .mesh_analysis import _grid_integers
from .mesh_fast import edge_order, few_squared_edges, keep_freed_memory, small_pages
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
# (the session-7 per-element path, _residue_edges, _Vals, _compare, _roles_by_residues and
# _element_classes, is tests/core/uniform_fast_reference.py: the refinement uses _residues, _prove and
# the walk of _Orbits below)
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


def _residues(points: np.ndarray, triangles: np.ndarray, top, level: int):
    """``(R0, R1, scale)``, in the layout :func:`_prove` takes: per element its squared edges
    ``e01, e12, e02`` on its own dyadic grid modulo 2^64 (``R0 (3, n)`` uint64) and modulo p
    (``R1 (3, n)`` int64, -1 where not computed; None: nowhere), ``scale (n,)`` the log2 of the squared grid unit
    in natural units (tests/core/uniform_fast_reference.py's ``_residue_edges``, transposed).
    ``top (n,)``: the largest float squared edge: the residues modulo p only of the elements whose
    values in grid units are so large that
    the floats' bound on a form at ``level`` may reach 2^62 (else read modulo 2^64 alone)."""
    c = np.take(points, triangles, axis=0)  # (n, 3, 2); take: several times faster than fancy indexing
    n = c.shape[0]
    fr, ex = np.frexp(c)
    m = (fr * 2.0**53).astype(np.int64)  # exact: c = m·2^(ex - 53)
    zero = m == 0
    q = ex.astype(np.int64)
    q[zero] = 1 << 20
    qq = q.reshape(n, 6)
    e0 = np.minimum(np.minimum(np.minimum(qq[:, 0], qq[:, 1]), np.minimum(qq[:, 2], qq[:, 3])),
                    np.minimum(qq[:, 4], qq[:, 5]))
    k = q - e0[:, None, None]
    k[zero] = 0
    r64 = np.where(k < 64, m.view(np.uint64) << np.minimum(k, 63).astype(np.uint64), np.uint64(0))
    R0 = np.empty((3, n), np.uint64)
    for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
        dx = r64[:, w, 0] - r64[:, u, 0]
        dx *= dx
        dy = r64[:, w, 1] - r64[:, u, 1]
        dy *= dy
        np.add(dx, dy, out=R0[col])  # wrapping: exact modulo 2^64
    e0 -= 53
    scale = e0 * -2
    R1 = None
    with np.errstate(over="ignore", invalid="ignore"):
        big = np.flatnonzero(~(np.ldexp(top, scale) * (5.0**level * 2.0**-45) < 2.0**61))
    if big.size:
        R1 = np.full((3, n), -1, np.int64)
        # 2^31 = 1 (mod p): 2^k = 2^(k mod 31)
        rp = np.mod(m[big], _P) * np.left_shift(1, k[big] % 31) % _P
        for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
            dx, dy = rp[:, w, 0] - rp[:, u, 0], rp[:, w, 1] - rp[:, u, 1]  # in (-p, p): squares < 2^62
            R1[col, big] = (dx * dx % _P + dy * dy % _P) % _P
    return R0, R1, scale


# --------------------------------------------------------------------------- classes per element, by linear forms
# Every class of an element's orbit is an integer linear combination of the element's sorted exact
# squared edges x = (a, b, c): class 0 is x, and f(t) = sort(b, c, 2(b + c) - a) only adds, doubles
# and reorders, so class j is M_j·x for an integer matrix M_j fixed by the signs met on the way.
# Each sign the orbit needs is the sign of a linear form k·x: zero when k is (identically), else
# proved from the float squared edges (:func:`_prove`), else from their residues.  An orbit
# closes (class j+1 equals class i) identically when M_{j+1} = M_i (as f(f(t)) = t whenever
# 2(b + c) - a is the largest edge: most elements at level 2), else where the three forms
# (M_{j+1} - M_i)·x are all zero.  The paths of matrices met are the nodes of one tree
# (:class:`_Orbits`), and every element walks it at once: per step one product by the
# coefficients of its node's forms.
_ID = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
#: a linear form's sign is proved by floats when ``|v| > _FORM_REL·S``, ``S = Σ|k_i|·x_i``: the
#: inputs' errors (``4.0011u·S``, each squared edge within ``4.001u`` relative) and the evaluation's
#: (``γ_3·S``, three products and sums) are below ``7.01u·S``; ``S`` is computed within ``γ_3``
_FORM_REL = 2.0**-49
_FORM_MAX = 2**40  # larger coefficients: left to the exact path


def _comb(*terms):
    """``Σ k·v`` of coefficient triples ``(k, v)``."""
    return tuple(sum(k * v[i] for k, v in terms) for i in range(3))


@np.errstate(all="ignore")
def _residue_signs(v, err, f0, f1, scale):
    """``(sign, ok)``: the exact signs of integers known by a float ``v`` within ``err`` (natural
    units, ``|v| <= err(1 + 4u)``: the floats did not decide) and their residues ``f0`` (mod 2^64)
    and ``f1`` (mod p, -1: not computed), ``scale`` the log2 of the grid unit: below 2^62 grid
    units an integer is its residue mod 2^64 read as signed; up to M/2 > 2^93 by Garner."""
    bound = np.ldexp((np.abs(v) * (1 + 2 * _U) + err * (1 + 4 * _U)) * (1 + 4 * _U), scale)
    small = bound < 2.0**62  # False for nan too
    s = np.sign(f0.view(np.int64)).astype(np.int8)
    ok = small | ((bound < 2.0**_MOD_LOG2) & (f1 >= 0))
    g = np.flatnonzero(ok & ~small)
    if g.size:
        r0g, r1 = f0[g], f1[g] % _P
        k = (r1 - (r0g % np.uint64(_P)).astype(np.int64)) % _P * _INV64 % _P  # f ≡ r0 + 2^64·k (mod M)
        neg = (k > _HALF) | ((k == _HALF) & (r0g >= np.uint64(1 << 63)))
        s[g] = np.where((r0g == 0) & (k == 0), 0, np.where(neg, -1, 1))
    return s, ok


def _form_into(out, k, X, tmp):
    """``out = k·X`` (``k`` three Python integers, ``X (3, n)``), term by term."""
    first = True
    for c, x in zip(k, X):
        if c == 0:
            continue
        if first:
            if c == 1:
                np.copyto(out, x)
            elif c == -1:
                np.negative(x, out=out)
            else:
                np.multiply(x, float(c), out=out)
            first = False
        elif c == 1:
            out += x
        elif c == -1:
            out -= x
        else:
            np.multiply(x, float(c), out=tmp)
            out += tmp


def _take_res(res, sel):
    """The residues ``res`` (:func:`_prove`) of the columns ``sel``."""
    if res is None:
        return None
    return np.take(res[0], sel, axis=1), None if res[1] is None else np.take(res[1], sel, axis=1), res[2][sel]


def _form_residues(Kt, R0, R1, col):
    """``(f0, f1)``: the residues mod 2^64 and mod p (-1: not computed; ``R1`` None: none are) of the
    forms of coefficients ``Kt (3, q)`` at the columns ``col`` of the edges' residues."""
    Ku = Kt.view(np.uint64)
    f0 = Ku[0] * R0[0][col]  # wrapping: exact mod 2^64
    f0 += Ku[1] * R0[1][col]
    f0 += Ku[2] * R0[2][col]
    if R1 is None:
        return f0, np.full(col.size, -1, np.int64)
    r1 = np.take(R1, col, axis=1)
    Kt = Kt % _P
    Kt *= r1
    Kt %= _P
    f1 = Kt.sum(axis=0) % _P
    f1[r1[0] < 0] = -1
    return f0, f1


_COEFFS: dict = {}


def _coefficients(forms) -> np.ndarray:
    """``(3, m)`` int64: the coefficients of ``forms`` (cached)."""
    K = _COEFFS.get(forms)
    if K is None:
        K = _COEFFS[forms] = np.array(forms, np.int64).T.copy()
    return K


_FLOAT_COEFFS: dict = {}


def _float_coefficients(forms):
    """``(K (m, 3) float64, rel (m,))``: the coefficients of ``forms`` and ``_FORM_REL·|k|_1`` (-inf
    for an identically zero form: proved, its value 0 exactly), cached."""
    c = _FLOAT_COEFFS.get(forms)
    if c is None:
        K = np.array(forms, np.float64).reshape(len(forms), 3)
        rel = np.abs(K).sum(axis=1) * _FORM_REL
        rel[rel == 0] = -np.inf
        c = _FLOAT_COEFFS[forms] = (K, rel)
    return c


@np.errstate(all="ignore")
def _prove(forms, X, res, top=None):
    """``(sign (m, n) int8, unproved (m, n) bool)``: the exact signs of the ``m`` linear forms
    ``forms`` (triples of Python integers, ``|k| <= _FORM_MAX``) at the columns of ``X (3, n)``
    (float squared edges, each within ``4.001u`` of the exact one relative, in ``_FLOAT_RANGE``;
    ``top (n,)`` the largest of each column, None: ``X[0]``, sorted columns).  Proved by floats:
    an inner product of three terms is within ``γ_3·S`` of the exact one in any order, with or
    without fused multiply-adds (``S = Σ|k_i|·x_i``), so within ``7.01u·S`` of the exact form with
    the inputs' errors; ``|v| > _FORM_REL·|k|_1·top >= _FORM_REL·S`` (computed, within ``2u``)
    proves the sign.  Else by the columns' residues ``res = (R0 (3, n) uint64, R1 (3, n) int64,
    scale (n,))`` (None: floats only).  Identically zero forms are 0."""
    m, n = len(forms), X.shape[1]
    top = X[0] if top is None else top
    if n <= _CHUNK:  # one product (few columns: the calls cost more than the arithmetic)
        Kf, rel = _float_coefficients(forms)
        v = np.matmul(Kf, X, out=np.empty((m, n)))
        S = np.multiply(rel[:, None], top, out=np.empty((m, n)))
    else:  # term by term (no BLAS temporaries on long columns)
        v = np.zeros((m, n))
        S = np.empty((m, n))
        tmp = np.empty(n)
        for f, k in enumerate(forms):
            if k == (0, 0, 0):
                S[f] = -1.0  # v = 0 exactly: proved
                continue
            _form_into(v[f], k, X, tmp)
            np.multiply(top, _FORM_REL * float(abs(k[0]) + abs(k[1]) + abs(k[2])), out=S[f])
    unproved = ~(np.abs(v) > S)  # True for nan
    sign = (v > 0).view(np.int8) - (v < 0).view(np.int8)
    if res is not None:
        q = np.flatnonzero(unproved)
        R0, R1, scale = res
        if 4 * q.size >= unproved.size:  # many: the residues mod 2^64 of every form at once (no gathers)
            Ku = _coefficients(forms).view(np.uint64)
            f0 = Ku[0][:, None] * R0[0]  # wrapping: exact mod 2^64
            f0 += Ku[1][:, None] * R0[1]
            f0 += Ku[2][:, None] * R0[2]
            bound = np.ldexp((np.abs(v) * (1 + 2 * _U) + S * (1 + 4 * _U)) * (1 + 4 * _U), scale)
            small = bound < 2.0**62  # (as _residue_signs) False for nan too
            small &= unproved
            np.copyto(sign, np.sign(f0.view(np.int64)).astype(np.int8), where=small)
            unproved &= ~small
            q = np.flatnonzero(unproved) if R1 is not None else q[:0]  # the rest: by Garner, where computed
        if q.size:
            f, col = np.divmod(q, n)
            Kt = np.take(_coefficients(forms), f, axis=1)  # (3, q)
            f0, f1 = _form_residues(Kt, R0, R1, col)
            sg, ok = _residue_signs(v.reshape(-1)[q], S.reshape(-1)[q], f0, f1, scale[col])
            sign.reshape(-1)[q] = sg
            unproved.reshape(-1)[q] = ~ok
    return sign, unproved


@np.errstate(all="ignore")
def _prove_rows(forms: list, gi, X, res, top=None):
    """:func:`_prove` of column ``r`` by the forms ``forms[gi[r]]`` (each ``m`` forms), with every
    column's coefficients gathered (one pass whatever the number of groups)."""
    m, n = len(forms[0]), X.shape[1]
    top = X[0] if top is None else top
    K = np.array(forms, np.int64)  # (G, m, 3)
    Kr = np.ascontiguousarray(K.transpose(1, 2, 0), np.float64)[:, :, gi]  # (m, 3, n)
    v = np.multiply(Kr[:, 0], X[0], out=np.empty((m, n)))  # C order: its flat view is written below
    Kr[:, 1] *= X[1]
    v += Kr[:, 1]
    Kr[:, 2] *= X[2]
    v += Kr[:, 2]
    norm = np.ascontiguousarray(np.abs(K).sum(axis=2).T, np.float64) * _FORM_REL  # (m, G)
    norm[norm == 0] = -np.inf  # identically zero: v = 0 exactly, proved
    S = np.multiply(norm[:, gi], top, out=np.empty((m, n)))
    unproved = ~(np.abs(v) > S)  # True for nan
    sign = (v > 0).view(np.int8) - (v < 0).view(np.int8)
    if res is not None:
        q = np.flatnonzero(unproved)
        if q.size:
            R0, R1, scale = res
            f, col = np.divmod(q, n)
            Kt = K[gi[col], f].T.copy()  # (3, q)
            f0, f1 = _form_residues(Kt, R0, R1, col)
            sg, ok = _residue_signs(v.reshape(-1)[q], S.reshape(-1)[q], f0, f1, scale[col])
            sign.reshape(-1)[q] = sg
            unproved.reshape(-1)[q] = ~ok
    return sign, unproved


def _prove_groups(forms: list, gi, X, res):
    """:func:`_prove` of column ``r`` by the forms ``forms[gi[r]]`` (each ``m`` forms; columns
    ``gi < 0``: none, sign 0, proved): the largest group over every column when it holds half of
    them, the other columns in one pass (:func:`_prove_rows`)."""
    n, m = X.shape[1], len(forms[0])
    counts = np.bincount(gi[gi >= 0], minlength=len(forms))
    big = int(counts.argmax())
    if counts[big] == n:
        return _prove(forms[big], X, res)
    if 2 * counts[big] >= n:
        sign, unproved = _prove(forms[big], X, res)
        sel = np.flatnonzero(gi != big)
    else:
        sign, unproved = np.zeros((m, n), np.int8), np.zeros((m, n), bool)
        sel = np.arange(n)
    if sel.size:
        g = gi[sel]
        out = g < 0
        g[out] = 0
        sg, up = _prove_rows(forms, g, np.take(X, sel, axis=1), _take_res(res, sel))
        up[:, out] = False
        sign[:, sel], unproved[:, sel] = sg, up
    return sign, unproved


def _present(keys, size: int) -> np.ndarray:
    """The distinct values of ``keys`` (non-negative, below ``size``), ascending, by a table."""
    seen = np.zeros(size, bool)
    seen[keys] = True
    return np.flatnonzero(seen)


#: the forms of a class and of the class after it, by the classes' matrices (pure: shared by every walk)
_SIGN_FORMS: dict = {}
_CLOSURES: dict = {}


def _sign_forms(M):
    """The forms ``d - b, d - c, b - c`` of the class of matrix ``M`` (None: coefficients too large)."""
    f = _SIGN_FORMS.get(M)
    if f is None:
        A, B, C = M
        D = _comb((2, B), (2, C), (-1, A))
        ks = (_comb((1, D), (-1, B)), _comb((1, D), (-1, C)), _comb((1, B), (-1, C)))
        f = _SIGN_FORMS[M] = ks if max(abs(c) for k in ks for c in k) <= _FORM_MAX else False
    return f


def _closure(hist, code):
    """``(N, forms, i0, ra, rb)`` after the classes of matrices ``hist`` (0 … j) when class j's
    signs are ``code``: the next class's matrix, the forms ``(j + 1)·3`` of its differences from
    classes 0 … j (None: too large), the class it equals identically (or None), the roles of the
    middle children."""
    key = (hist, code)
    c = _CLOSURES.get(key)
    if c is None:
        A, B, C = hist[-1]
        D = _comb((2, B), (2, C), (-1, A))
        b_, c_, d_ = code // 9 - 1, code // 3 % 3 - 1, code % 3 - 1
        le_b, le_c = b_ <= 0, c_ <= 0
        N = (B if le_b else D, C if le_c else (D if le_b else B), D if le_c else C)  # sorted (b, c, d)
        i0 = next((i for i, H in enumerate(hist) if H == N), None)
        F = tuple(_comb((1, n), (-1, h)) for H in hist for n, h in zip(N, H))
        big = max(abs(v) for f in F for v in f) > _FORM_MAX
        ra = tuple(int(v) for v in _ROLES[b_ + 1, c_ + 1, d_ + 1])
        rb = tuple(int(v) for v in _ROLES[c_ + 1, b_ + 1, 1 - d_])
        c = _CLOSURES[key] = (N, None if big else F, i0, ra, rb)
    return c


class _Orbits:
    """The tree of the orbits' paths to ``level``, shared by the elements that walk it: node 0 is
    class 0 (the identity matrix); a node holds the matrices of its classes 0 … j (``hist``) and its
    table rows so far (``tab``: the class after each class, the roles of its middle children); a
    path that closes, or reaches ``level``, ends in a leaf (``leaves``: node, count)."""

    def __init__(self, level: int):
        self.level = level
        self.hist = [(_ID,)]
        self.tab = [((), (), ())]
        self.kids: dict = {}
        self.leaves: list = []  # (node, count) per leaf

    def _kid(self, node, code, nxt):
        """``(node, leaf)`` after ``node`` with signs ``code`` and next class ``nxt`` (leaf -1: not an end)."""
        key = (node, code, nxt)
        k = self.kids.get(key)
        if k is None:
            N, _, _, ra, rb = _closure(self.hist[node], code)
            nxl, ral, rbl = self.tab[node]
            j = len(nxl)
            self.tab.append((nxl + (nxt,), ral + (ra,), rbl + (rb,)))
            self.hist.append(self.hist[node] + (N,))
            new = len(self.tab) - 1
            leaf = -1
            if nxt <= j or j + 1 == self.level:
                leaf = len(self.leaves)
                self.leaves.append((new, j + 1 if nxt <= j else j + 2))
            k = self.kids[key] = (new, leaf)
        return k

    def walk(self, X, res=None) -> np.ndarray:
        """The leaf ``(n,)`` of each column of ``X (3, n)`` (sorted float squared edges ``a, b, c``,
        in ``_FLOAT_RANGE``; ``res``: their residues as :func:`_prove` takes them), -1 where a sign
        or an equality is not proved."""
        n = X.shape[1]
        L = self.level
        leaf = np.full(n, -1, np.int64)
        if L == 0:
            if not self.leaves:
                self.leaves.append((0, 1))
            leaf[:] = 0
            return leaf
        act = np.arange(n)
        nd = np.zeros(n, np.int64)
        for j in range(L):
            if not act.size:
                break
            whole = act.size == n
            Xa = X if whole else np.take(X, act, axis=1)
            ra_ = res if whole else _take_res(res, act)
            # the signs of d - b, d - c, b - c at each element's class j
            nodes = _present(nd, len(self.tab)).tolist()
            ok = np.ones(act.size, bool)
            forms = [_sign_forms(self.hist[u][-1]) for u in nodes]
            gi = None
            if len(nodes) > 1:
                lut = np.zeros(nodes[-1] + 1, np.int64)
                lut[nodes] = np.arange(len(nodes))
                gi = lut[nd]
            for g, f in enumerate(forms):
                if f is False:  # coefficients too large: the exact path
                    ok &= (gi != g) if gi is not None else False
                    forms[g] = ((0, 0, 0),) * 3
            sg, up = _prove(forms[0], Xa, ra_) if gi is None else _prove_groups(forms, gi, Xa, ra_)
            ok &= ~(up[0] | up[1] | up[2])
            gk = nd * 27
            gk += sg[0] * 9
            gk += sg[1] * 3
            gk += sg[2]
            gk += 13
            # the class after class j: an earlier one i (the orbit closes) or a new one; a class
            # equal to class i identically is no other (classes 0 … j are distinct)
            gk[~ok] = -1
            groups = _present(gk[ok], len(self.tab) * 27).tolist()
            if not groups:
                break
            nxt = np.full(act.size, j + 1, np.int64)
            lut = np.full(groups[-1] + 1, -1, np.int64)
            Kc, same = [], []
            for key in groups:
                _, f, i0, _, _ = _closure(self.hist[key // 27], key % 27)
                if i0 is not None:
                    same.append((key, i0))
                elif f is None:  # coefficients too large: the exact path
                    ok &= gk != key
                else:
                    lut[key] = len(Kc)
                    Kc.append(f)
            if len(same) == len(groups):
                if len(same) == 1:
                    nxt[:] = same[0][1]
                else:
                    for key, i0 in same:
                        nxt[gk == key] = i0
            else:
                for key, i0 in same:
                    nxt[gk == key] = i0
                ci = lut[np.maximum(gk, 0)]
                ci[gk < 0] = -1
                if len(Kc) == 1 and not (ci < 0).any():
                    cs, cu = _prove(Kc[0], Xa, ra_)
                else:
                    cs, cu = _prove_groups(Kc, ci, Xa, ra_)
                cs, cu = cs.reshape(j + 1, 3, -1), cu.reshape(j + 1, 3, -1)
                nz = cs != 0
                eq = ~(cu | nz).any(axis=1)  # (j + 1, n): every form proved zero
                has = eq.any(axis=0)
                ev = ci >= 0
                nxt[ev & has] = eq.argmax(axis=0)[ev & has]
                nz &= ~cu
                # else proved different from every class
                ok &= ~ev | has | nz.any(axis=1).all(axis=0)
            # the next nodes
            gl = np.zeros(groups[-1] + 1, np.int64)
            gl[groups] = np.arange(len(groups))
            kk = gl[np.maximum(gk, 0)] * (j + 2) + nxt
            kk[~ok] = -1
            keys = _present(kk[ok], len(groups) * (j + 2)).tolist()
            nlut = np.full(keys[-1] + 1 if keys else 1, -1, np.int64)
            llut = np.full(nlut.size, -1, np.int64)
            for key in keys:
                g, v = divmod(key, j + 2)
                nlut[key], llut[key] = self._kid(groups[g] // 27, groups[g] % 27, v)
            kk = np.maximum(kk, 0)
            nn, ll = nlut[kk], llut[kk]
            end = ok & (ll >= 0)
            leaf[act[end]] = ll[end]
            go = ok & (ll < 0)
            act, nd = act[go], nn[go]
        return leaf

    def tables(self) -> _Leaves:
        """The leaves' tables, and a last row for the unproved (class 0 only)."""
        L = self.level
        G = len(self.leaves) + 1
        count = np.ones(G, np.int64)
        nx = np.full((G, L), -1, np.int64)
        ra = np.zeros((G, L, 3), np.intp)
        rb = np.zeros((G, L, 3), np.intp)
        for g, (node, c) in enumerate(self.leaves):
            count[g] = c
            nxl, ral, rbl = self.tab[node]
            k = len(nxl)
            if k:
                nx[g, :k] = nxl
                ra[g, :k] = ral
                rb[g, :k] = rbl
        return _Leaves(np.empty(0, np.int64), count, nx, ra, rb)


@dataclass
class _Leaves:
    """Elements sorted into groups ("leaves") of equal per-element tables (the reference
    ``_element_classes``'): ``leaf (n,)`` each element's group (-1: unproved, to be replaced), and
    per group ``count (G,)``,
    ``nx (G, level)``, ``ra``, ``rb`` ``(G, level, 3)``."""

    leaf: np.ndarray
    count: np.ndarray
    nx: np.ndarray
    ra: np.ndarray
    rb: np.ndarray

    def tables(self, rows=None):
        """Per element (or the elements ``rows``): ``count, nx, ra, rb`` (unproved rows: class 0 only)."""
        leaf = self.leaf if rows is None else self.leaf[rows]
        ok = leaf >= 0
        g = np.where(ok, leaf, self.count.size - 1)
        count, nx, ra, rb = self.count[g], self.nx[g], self.ra[g], self.rb[g]
        return count, nx, ra, rb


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
    """``count, nx, ra, rb`` per element (as the reference ``_element_classes`` gives them) from the exact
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


_GRIDS: dict = {}


def _grid(level: int) -> _Grid:
    """The level's barycentric grid (read-only arrays; kept up to level 6, a few kB)."""
    g = _GRIDS.get(level)
    if g is None:
        g = _make_grid(level)
        if level <= 6:
            for a in (g.ii, g.jj, g.lut):
                a.flags.writeable = False
            _GRIDS[level] = g
    return g


def _make_grid(level: int) -> _Grid:
    n = 1 << level
    w = n + 1
    i = np.arange(w, dtype=np.int64)
    ii = np.repeat(i, w - i)
    row_start = i * w - i * (i - 1) // 2
    jj = np.arange(ii.size, dtype=np.int64) - row_start[ii]
    lut = np.zeros(w * w, np.int64)
    lut[ii * w + jj] = np.arange(ii.size)
    return _Grid(n, w, ii, jj, lut)


# --------------------------------------------------------------------------- edges, one sort
def _ranks(key: np.ndarray, first: int = 0, step: int = 1):
    """``(rank, distinct)`` of sorted ``key``: ``first + step·`` each one's number among the distinct
    values, and those values (``np.unique``'s inverse and values of a sorted array): from where each
    run starts (one ``flatnonzero``, a ``take``, a ``repeat`` of the run lengths; no boolean mask
    indexing and no ``cumsum``, both several times slower)."""
    n = key.size
    new = np.empty(n, bool)
    new[0] = True
    np.not_equal(key[1:], key[:-1], out=new[1:])
    start = np.flatnonzero(new)
    length = np.empty_like(start)
    np.subtract(start[1:], start[:-1], out=length[:-1])
    length[-1] = n - start[-1]
    ranks = np.arange(first, first + step * start.size, step, dtype=np.int64)
    return np.repeat(ranks, length), np.take(key, start)


def _edge_numbers(tri: np.ndarray, V: int, first: int = 0, step: int = 1):
    """``(edge_u, edge_w, eid, edges)``: the mesh's edges, sorted by (lower, higher) point number
    (``edges (E, 2)``, ``edge_u`` and ``edge_w`` its columns), and per element the numbers of its
    edges ``(v0, v1), (v0, v2), (v1, v2)`` (``eid (T, 3)``), as ``np.unique`` of the keys
    ``lower·V + higher`` numbers them.  When a key and its position fit in 63 bits together they are
    sorted as one int64 (one value sort, no argsort), else by np.unique; when ``lower·2^vb + higher``
    (``2^vb >= V``: the same order) does, that key (its columns by shifts and masks, not division),
    and ``eid`` is then a view of a ``(3, T)`` array (each edge's column contiguous).  ``first``, ``step``:
    ``eid`` holds ``first + step·`` the edges' numbers (the number of an edge's first point)."""
    T = tri.shape[0]
    n = 3 * T
    ib = max(n - 1, 1).bit_length()
    vb = max(V - 1, 1).bit_length()
    if 2 * vb + ib <= 63 and T > _EDGE_BLOCK:  # the same keys, in blocks
        return _edge_numbers_blocked(tri, V, first, step, ib, vb)
    if 2 * vb + ib <= 63:  # keys lower·2^vb + higher (the same order), no multiplication or division
        t0, t1, t2 = tri[:, 0], tri[:, 1], tri[:, 2]
        key = np.empty((3, T), np.int64)  # edge-major: position k·T + t (its eid rows are contiguous)
        for r, (x, y) in enumerate(((t0, t1), (t0, t2), (t1, t2))):
            kr = key[r]
            np.minimum(x, y, out=kr)
            kr <<= vb
            kr |= np.maximum(x, y)
            kr <<= ib
        key = key.reshape(n)
        key |= np.arange(n, dtype=np.int64)
        key.sort()
        pos = key & ((1 << ib) - 1)
        key >>= ib
        eid = np.empty(n, np.int64)
        eid[pos], ukey = _ranks(key, first, step)
        edges = np.empty((ukey.size, 2), np.int64)
        u, w = edges[:, 0], edges[:, 1]
        np.right_shift(ukey, vb, out=u)
        np.bitwise_and(ukey, (1 << vb) - 1, out=w)
        return u, w, eid.reshape(3, T).T, edges
    a = np.take(tri, [0, 0, 1], axis=1, out=np.empty((T, 3), np.int64))  # C order: reshaped as views
    b = np.take(tri, [1, 2, 2], axis=1, out=np.empty((T, 3), np.int64))
    key = np.minimum(a, b)
    key *= V
    key += np.maximum(a, b, out=b)
    ib = max(n - 1, 1).bit_length()
    if max(V * V - 1, 1).bit_length() + ib <= 63:
        key <<= ib
        key += np.arange(0, n, 3, dtype=np.int64)[:, None]  # the position 3t + k (no arange of 3T)
        key[:, 1] += 1
        key[:, 2] += 2
        key = key.reshape(n)
        key.sort()
        pos = np.bitwise_and(key, (1 << ib) - 1, out=a.reshape(n))  # a, b reused: fewer fresh pages
        key >>= ib
        eid = np.empty(n, np.int64)
        eid[pos], ukey = _ranks(key, first, step)
    else:
        ukey, eid = np.unique(key.reshape(n), return_inverse=True)
        if (first, step) != (0, 1):
            eid *= step
            eid += first
    edges = np.empty((ukey.size, 2), np.int64)
    u, w = edges[:, 0], edges[:, 1]
    np.floor_divide(ukey, V, out=u)
    np.multiply(u, V, out=w)
    np.subtract(ukey, w, out=w)
    return u, w, eid.reshape(T, 3), edges


#: elements per block of the edge keys (and 4x as many sorted keys per block after the sort) of
#: :func:`_edge_numbers_blocked`; a mesh of at most this many elements takes the one pass
_EDGE_BLOCK = 16384


def _edge_numbers_blocked(tri: np.ndarray, V: int, first: int, step: int, ib: int, vb: int):
    """:func:`_edge_numbers` (the same numbers; ``eid`` int32 where they fit, below) with its keys ``lower·2^vb + higher`` and their
    positions made in blocks of :data:`_EDGE_BLOCK` elements, and the sorted keys read in blocks of
    4x as many (each block's positions, runs and ranks stay in the cache: no whole-mesh temporary
    but the keys and ``eid``); a run of equal keys may go on from one block into the next.  ``eid``
    is int32 where every number fits (``first + step·3T < 2^31``): its scatter, the one random access
    of the pass, moves half the bytes (1 M elements to level 1: ~5 % of the call)."""
    T = tri.shape[0]
    n = 3 * T
    B = _EDGE_BLOCK
    key = np.empty((3, T), np.int64)  # edge-major: position k·T + t (its eid rows are contiguous)
    at = np.arange(B, dtype=np.int64)
    tmp = np.empty(B, np.int64)
    for c0 in range(0, T, B):
        k = min(B, T - c0)
        tb = tri[c0:c0 + k]
        t0, t1, t2 = tb[:, 0], tb[:, 1], tb[:, 2]
        for r, (x, y) in enumerate(((t0, t1), (t0, t2), (t1, t2))):
            kr = key[r, c0:c0 + k]
            np.minimum(x, y, out=kr)
            kr <<= vb
            kr |= np.maximum(x, y, out=tmp[:k])
            kr <<= ib
            kr |= at[:k]
            kr += r * T + c0  # (the low ib bits were 0 below it: the position k·T + t)
    key = key.reshape(n)
    key.sort()
    edt = np.int32 if first + step * n < 2**31 else np.int64
    eid = np.empty(n, edt)
    ukey = np.empty(n, np.int64)  # the distinct keys (at most n), in order
    mask = (1 << ib) - 1
    Bs = 4 * B
    pos = np.empty(min(Bs, n), np.int64)
    new = np.empty(min(Bs, n), bool)
    E, prev = 0, -1
    for c0 in range(0, n, Bs):
        k = min(Bs, n - c0)
        kb = key[c0:c0 + k]
        p = np.bitwise_and(kb, mask, out=pos[:k])
        kb >>= ib
        nb = new[:k]
        nb[0] = kb[0] != prev
        np.not_equal(kb[1:], kb[:-1], out=nb[1:])
        start = np.flatnonzero(nb)
        ns = start.size
        on = int(ns == 0 or start[0] != 0)  # the block's first run goes on from the last block's
        length = np.empty(ns + on, np.int64)
        if ns:
            np.subtract(start[1:], start[:-1], out=length[on:-1])
            length[-1] = k - start[-1]
            if on:
                length[0] = start[0]
        else:
            length[0] = k
        ranks = np.arange(first + step * (E - on), first + step * (E + ns), step, dtype=edt)
        eid[p] = np.repeat(ranks, length)
        np.take(kb, start, out=ukey[E:E + ns])
        E += ns
        prev = int(kb[-1])
    ukey = ukey[:E]
    edges = np.empty((E, 2), np.int64)
    u, w = edges[:, 0], edges[:, 1]
    np.right_shift(ukey, vb, out=u)
    np.bitwise_and(ukey, (1 << vb) - 1, out=w)
    return u, w, eid.reshape(3, T).T, edges


# --------------------------------------------------------------------------- level 1 by floats
def _perm_code(r) -> int:
    return int(r[0]) * 3 + int(r[1])


def _level1_face_table() -> np.ndarray:
    """``tab[pr·81 + pa·9 + pb]``: the 12 entries of an element's four level-1 faces as positions in
    ``(v0, v1, v2, m01, m02, m12)`` (its vertices, then the points of its edges), for roles
    ``(P, Q, X)`` of code ``pr`` and middle-children roles of codes ``pa``, ``pb`` (code
    ``r0·3 + r1``): ``(P, M, A), (M, Q, B), (M, X, A)[ra], (M, X, B)[rb]``, as the descent makes them."""
    mid = {frozenset((0, 1)): 3, frozenset((0, 2)): 4, frozenset((1, 2)): 5}
    perms = list(itertools.permutations(range(3)))
    tab = np.zeros((729, 12), np.int64)
    for p, q, x in perms:
        M, A, B = mid[frozenset((p, q))], mid[frozenset((p, x))], mid[frozenset((q, x))]
        for ra in perms:
            for rb in perms:
                c2, c3 = (M, x, A), (M, x, B)
                tab[_perm_code((p, q)) * 81 + _perm_code(ra) * 9 + _perm_code(rb)] = [
                    p, M, A, M, q, B, *(c2[k] for k in ra), *(c3[k] for k in rb)]
    return tab


def _level1_sure_codes() -> np.ndarray:
    """``tab[sig]``: the face-table code of an element whose squared edges are strictly ordered,
    ``sig = 16·[e01 > e12] + 8·[e01 > e02] + 4·[e12 > e02] + 2·[d > b] + [d > c]`` (``d = 2(b + c) - a``,
    ``a > b > c`` the sorted squared edges, so ``sign(b - c) = 1``); -1 for the cyclic orders, which
    no three numbers have."""
    tab = np.full(32, -1, np.int64)
    for sig in range(32):
        s = [1 if sig >> k & 1 else -1 for k in (4, 3, 2, 1, 0)]
        roles = _ROLES[s[0] + 1, s[1] + 1, s[2] + 1]
        if roles[0] < 0:
            continue
        smb, smc = s[3], s[4]
        ra, rb = _ROLES[smb + 1, smc + 1, 2], _ROLES[smc + 1, smb + 1, 0]
        if ra[0] < 0 or rb[0] < 0:  # d > b but d < c < b: no numbers do that
            continue
        tab[sig] = _perm_code(roles[:2]) * 81 + _perm_code(ra) * 9 + _perm_code(rb)
    return tab


_L1_FACES = _level1_face_table()
_L1_FACES_2048 = _L1_FACES * 2048  # (the blocks' table, made once; read-only)
_L1_FACES_2048.flags.writeable = False
#: roles ``(P, Q, X)`` by the three role bits of :func:`_level1_sure_codes` (``sig >> 2``; strict orders)
_SIG_ROLES = _ROLES[[2 * (b >> 2 & 1) for b in range(8)], [2 * (b >> 1 & 1) for b in range(8)],
                    [2 * (b & 1) for b in range(8)]].astype(np.int64)
#: elements per block of the level-1 float pass (its dozen temporaries stay in the cache)
_CHUNK = 16384
_L1_SURE = _level1_sure_codes()


@np.errstate(all="ignore")
def _level1_by_floats(pts: np.ndarray, tri: np.ndarray, with_sig: bool = False, X=None):
    """``(code, sure)`` per element: its level-1 face-table code (:func:`_level1_face_table`) where
    it is proved by floats alone, and then its middle children are of a new class (``nx[:, 0] = 1``,
    ``d != a``): the squared edges in ``_FLOAT_RANGE`` and the signs of five linear forms of the
    sorted ones ``a >= b >= c`` proved: ``a - b`` and ``b - c`` (strictly ordered), ``d - b = b + 2c - a``,
    ``d - c = 2b + c - a`` and ``(d - a)/2 = b + c - a``.  A form ``v = Σ k_i·x_i`` of the float squared
    edges (each within ``4.001u`` of the exact one, relative), its terms summed in any order, is
    within ``γ_3·S' + 4.001u·S < 7.01u·S`` of the exact form (``S = Σ|k_i|·x_i``, ``S'`` the same of the
    floats, four terms at most); the computed ``S`` is within ``γ_3`` of ``S'``, so ``2^50·|v| > S``
    (computed; the power of two exact) proves the sign.  Elsewhere (``sure`` False) ``code`` is to
    be replaced.  ``with_sig``: and ``sig``, the bits of the signs (:func:`_level1_sure_codes`).
    ``X (3, n)``: the squared edges are written there."""
    e01, e12, e02 = _squared_edges(pts, tri, X)
    srt = np.empty((3, e01.size))
    a, b, c = srt  # a sorting network: values moved, none rounded
    np.maximum(e01, e12, out=a)
    np.minimum(e01, e12, out=c)
    np.minimum(a, e02, out=b)
    np.maximum(a, e02, out=a)
    np.maximum(c, b, out=b)
    np.minimum(c, e02, out=c)
    # (comparisons of floats are exact: where sure, the exact ones)
    return _level1_by_sorted(a, b, c, edge_order(e01, e12, e02), with_sig)


def _sorted_edges(mesh, T: int):
    """``((La, Lb, Lc), order)``: the float squared edges sorted descending and the order of the
    unsorted ones (:func:`fourtle.core.mesh_fast.element_floats` with ``order``) that
    :func:`fourtle.io.mesh_read.from_arrays` computed for its checks and keeps with the mesh for the
    report (read here, not taken: the report takes them); None when it did not (or the report took
    them)."""
    d = getattr(mesh, "__dict__", {})
    floats, order = d.get("_floats"), d.get("_edge_order")
    if floats is None or order is None or len(order) != T or len(floats[0][0]) != T:
        return None
    return floats[0], order


@np.errstate(all="ignore")
def _level1_by_sorted(a, b, c, order, with_sig: bool = False):
    """:func:`_level1_by_floats` (the same ``(code, sure)``, bit for bit) of elements whose float
    squared edges are known sorted, ``a >= b >= c``, with the order of the unsorted ones
    (``order = 4·[e01 > e12] + 2·[e01 > e02] + [e12 > e02]``, the top three bits of its ``sig``): the
    same squared edges (``fl(fl(dx²) + fl(dy²))`` of ``dx = fl(x1 - x0)``), the same five forms."""
    n = a.size
    V = np.empty((5, n))  # the forms a - b, b - c, d - b, d - c, (d - a)/2
    S = np.empty((5, n))  # and their S
    np.subtract(a, b, out=V[0])
    np.subtract(b, c, out=V[1])
    np.add(b, c, out=S[1])
    np.subtract(S[1], a, out=V[4])
    np.add(V[4], c, out=V[2])
    np.add(V[4], b, out=V[3])
    np.add(a, b, out=S[0])
    np.add(S[0], c, out=S[4])
    np.add(S[4], c, out=S[2])
    np.add(S[4], b, out=S[3])
    sig = order << 2
    sig |= np.greater(V[2], 0).view(np.uint8) << 1
    sig |= np.greater(V[3], 0).view(np.uint8)
    np.abs(V, out=V)
    V *= 2.0**50
    lo, hi = _FLOAT_RANGE
    sure = np.greater(V, S).all(axis=0)  # False for nan
    sure &= c >= lo
    sure &= a <= hi
    code = np.take(_L1_SURE, sig)
    sure &= code >= 0
    if with_sig:
        return code, sure, sig
    return code, sure


# --------------------------------------------------------------------------- refinement
#: up to this level faces are made once per topology (a leaf of :class:`_Orbits` and the roles), above it per element
_TEMPLATE_LEVEL = 5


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


@np.errstate(all="ignore")
def _squared_edges(pts: np.ndarray, tri: np.ndarray, out=None):
    """The float squared edges ``e01, e12, e02`` of every element, each ``fl(fl(dx²) + fl(dy²))`` of
    ``dx = fl(x1 - x0)`` (within ``4.001u`` of the exact one, see ``_FLOAT_MARGIN``); ``out (3, n)``:
    written there (its rows returned).  The corners by one gather ``(3, n, 2)`` (each corner's points
    one contiguous block: every difference is of two long rows)."""
    n = tri.shape[0]
    p3 = np.take(pts if pts.shape[1] == 2 else pts[:, :2], tri.T, axis=0)
    d = np.empty((3, n, 2))
    np.subtract(p3[1], p3[0], out=d[0])
    np.subtract(p3[2], p3[1], out=d[1])
    np.subtract(p3[2], p3[0], out=d[2])
    d *= d
    if out is None:
        out = np.empty((3, n))
    np.add(d[:, :, 0], d[:, :, 1], out=out)
    return out[0], out[1], out[2]


_EDGE_OF = np.array([[-1, 0, 2], [0, -1, 1], [2, 1, -1]])  # vertices -> column of (e01, e12, e02)
#: the role comparisons as forms of the squared edges (e01, e12, e02): e01 - e12, e01 - e02, e12 - e02
_ROLE_FORMS = ((1, -1, 0), (1, 0, -1), (0, 1, -1))


def _edges_and_residues(pts, tri, level: int):
    """``(X, ok, top, res)`` of the elements ``tri``: their float squared edges ``X (3, n)`` (e01,
    e12, e02), ``ok`` where all three are in ``_FLOAT_RANGE`` (elsewhere the floats' bounds prove
    nothing), the largest of each, and their residues (:func:`_residues`)."""
    X = np.stack(_squared_edges(pts, tri))
    lo, hi = _FLOAT_RANGE
    ok = ((X >= lo) & (X <= hi)).all(axis=0)
    top = np.maximum(np.maximum(X[0], X[1]), X[2])
    return X, ok, top, _residues(pts, tri, top, level)


def _role_signs(X, top, res):
    """``(sc, unproved)``: the sign code ``9·s0 + 3·s1 + s2 + 13`` of ``e01 - e12, e01 - e02, e12 - e02``
    (:func:`_prove`) and where a sign is not proved."""
    sg, up = _prove(_ROLE_FORMS, X, res, top=top)
    sc = sg[0] * 9
    sc += sg[1] * 3
    sc += sg[2]
    sc += 13
    return sc, up.any(axis=0)


def _exact_roles(pts, tri, X, top, res, ok):
    """:func:`element_roles` from the float squared edges ``X (3, n)`` and their residues (as
    :func:`_edges_and_residues` gives them): the three comparisons as forms (:func:`_prove`); the
    elements neither proves (or ``ok`` False: floats out of range) from their exact integers."""
    sc, up = _role_signs(X, top, res)
    roles = np.take(_ROLES.reshape(27, 3), sc, axis=0).astype(np.int64)
    bad = np.flatnonzero(up | ~ok)
    if bad.size:
        roles[bad] = element_roles(pts, tri[bad])
    return roles


#: forms of the sorted squared edges (a, b, c), d = 2(b + c) - a: d - b, d - c, b - c, d - a, a - b, a - c
_ACUTE_FORMS = ((-1, 1, 2), (-1, 2, 1), (0, 1, -1), (-2, 2, 2), (1, -1, 0), (1, 0, -1))


def _acute_leaves(orbits, X, res):
    """``(leaf, rest)``: the leaves of the columns of ``X`` (sorted squared edges, their residues
    ``res``) whose class 1 is ``(d, b, c)`` (``d > b``) and new (``d != a``), ties or not: then the
    class after it is sort(b, c, 2(b + c) - d) = sort(b, c, a) = class 0, so the path is fixed by the
    signs of ``d - c``, ``b - c`` (class 0) and of ``a - b, a - c, b - c`` (class 1), all proved in one
    pass of forms (floats or residues); ``rest``: the other columns (leaf -1), to be walked."""
    sg, up = _prove(_ACUTE_FORMS, X, res)
    fast = ~up.any(axis=0) & (sg[0] > 0) & (sg[3] != 0)
    return _acute_of_signs(orbits, sg, fast), np.flatnonzero(~fast)


def _acute_of_signs(orbits, sg, fast):
    """The leaves (-1 elsewhere) of the columns ``fast`` of the exact signs ``sg (6, n)`` of
    :data:`_ACUTE_FORMS` (:func:`_acute_leaves`: ``d > b`` and ``d != a`` there)."""
    leaf = np.full(sg.shape[1], -1, np.int64)
    key = sg[1] * 3  # the signs of b - c, d - c, a - b, a - c as digits 1, 3, 9, 27 (+ 1 each)
    key += sg[2]
    key += sg[4] * 9
    key += sg[5] * 27
    key += 40
    for k in _present(key[fast].astype(np.int64), 81).tolist():
        bc, dc, ab, ac = k % 3, k // 3 % 3, k // 9 % 3, k // 27
        node, lf = orbits._kid(0, 18 + dc * 3 + bc, 1)  # d - b > 0
        if lf < 0:  # class 1 = (d, b, c): its d is a; the next class is class 0
            node, lf = orbits._kid(node, ab * 9 + ac * 3 + bc, 0)
        leaf[fast & (key == k)] = lf
    return leaf


def _acute_forms_rows():
    """By the role sign code ``sc``: the rows of :data:`_ACUTE_FORMS` (``d - b, d - c, b - c, d - a,
    a - b, a - c`` of the sorted squared edges) among the twelve :data:`_L1_ALL` of the unsorted ones,
    and the sign each is read with (``d - a`` as ``b + c - a``, half of it)."""
    role_row = {(0, 1): (0, 1), (1, 0): (0, -1), (0, 2): (1, 1), (2, 0): (1, -1), (1, 2): (2, 1), (2, 1): (2, -1)}
    rows = np.zeros((27, 6), np.intp)
    flip = np.ones((27, 6), np.int8)
    for sc in range(27):
        if _SC_RC[sc] < 0:
            continue
        a, b, c = (int(v) for v in _SC_COLS[sc])
        rows[sc, :4] = _L1_ROWS[sc]
        flip[sc, 2] = _L1_FLIP[sc]
        (rows[sc, 4], flip[sc, 4]), (rows[sc, 5], flip[sc, 5]) = role_row[(a, b)], role_row[(a, c)]
    return rows, flip


@np.errstate(all="ignore")
def _acute_by_level1_signs(pts, tri, d, orbits, leaf, roles):
    """The elements ``d`` the float pass left (mostly near ties): where the twelve level-1 signs are
    exact (:func:`_level1_signs`: floats or residues modulo 2^64, one pass) and class 1 is
    ``(d, b, c)`` and new, their roles and leaves (:func:`_acute_leaves`' from the same signs) are
    written into ``roles`` and ``leaf``; returns the others (for the residues' path)."""
    sg, ok, _ = _level1_signs(pts, tri[d])
    f = np.flatnonzero(ok)
    if not f.size:
        return d
    sc, s6 = _sign_rows(np.take(sg, f, axis=1), _AC_ROWS)  # (6, m)
    s6 *= np.take(_AC_FLIP, sc, axis=0).T
    fast = (s6[0] > 0) & (s6[3] != 0) & (np.take(_SC_RC, sc) >= 0)
    g = f[fast]
    if not g.size:
        return d
    leaf[d[g]] = _acute_of_signs(orbits, s6, fast)[fast]
    roles[d[g]] = np.take(_ROLES.reshape(27, 3), sc[fast], axis=0)
    rest = np.ones(d.size, bool)
    rest[g] = False
    return d[rest]


#: at most this many elements that neither the floats nor the level-1 signs decide go to
#: :func:`_few_exact` (their classes from their exact triples) instead of the residues' walk, whose
#: ~1 000 numpy calls cost ~2-3 ms whatever their number (a 10 k-element Triangle mesh leaves 39,
#: its exact right angles, to level 2)
_FEW_LEFT = 64


def _few_exact(pts, tri, d):
    """``(roles, triples)`` of the elements ``d`` one at a time on Python integers, or None where one
    is degenerate: their exact squared edges (:func:`fourtle.core.mesh_fast.few_squared_edges`, each
    on its own dyadic grid), the roles by them (:func:`exact.roles`, whose table :func:`element_roles`
    reads) and the reduced sorted triple (which does not depend on the grid)."""
    edges = few_squared_edges(pts, tri, d)
    if edges is None:
        return None
    roles = np.array([exact.roles(*e) for e in edges], np.int64).reshape(-1, 3)
    return roles, [exact.reduce_triple(exact.sort_desc(*e)) for e in edges]


@np.errstate(all="ignore")
def _element_tables(pts, tri, L: int, triple_of, floats_first: bool = True, given=None):
    """``(roles, leaves)``: the exact roles ``(T, 3)`` of the elements ``tri`` and their
    per-element tables (the reference ``_element_classes``') to level ``L`` as :class:`_Leaves` (no
    leaf -1), by the walk of
    :class:`_Orbits`: first by floats alone, the elements they leave from residues too, the few left
    then from their exact triples (``triple_of(i)`` the triple of row ``i``; one leaf per distinct
    triple, the tables of the per-shape reference _classes).  ``floats_first`` False: the elements
    are known to need residues (straight to them).  ``given``: the float squared edges sorted and
    their order (:func:`_sorted_edges`, what ``from_arrays`` made for its checks): the level-1 float
    pass reads them (the same bits as from the points)."""
    T = tri.shape[0]
    orbits = _Orbits(L)
    leaf = np.full(T, -1, np.int64)
    roles = np.zeros((T, 3), np.int64)
    if floats_first and L >= 1:
        # the level-1 float pass (in blocks that stay in the cache): where it proves the edges
        # strictly ordered and d = 2(b + c) - a > b, class 1 is (d, b, c), new (d != a proved), and the
        # class after it sort(b, c, 2(b + c) - d) = (a, b, c) = class 0 identically: every such
        # element has the same tables at every level
        sig = np.empty(T, np.int64)
        sure = np.empty(T, bool)
        for c in range(0, T, _CHUNK):
            b = slice(c, c + _CHUNK)
            if given is None:
                _, sure[b], sig[b] = _level1_by_floats(pts, tri[b], True)
            else:
                (La, Lb, Lc), order = given
                _, sure[b], sig[b] = _level1_by_sorted(La[b], Lb[b], Lc[b], order[b], True)
        roles = np.take(_SIG_ROLES, sig >> 2, axis=0)
        node, lf = orbits._kid(0, 26, 1)
        if lf < 0:
            node, lf = orbits._kid(node, 26, 0)
        dom = sure & (sig & 2 > 0)
        leaf[dom] = lf
        sure &= ~dom  # the others proved strictly ordered: walked by floats from class 0 …
        s = np.flatnonzero(sure)
        if s.size <= max(256, T >> 4):  # … or, when few, with the elements left to residues (one walk)
            s = s[:0]
        if given is not None:  # (sorted already)
            X = np.empty((3, s.size))
            for k in range(3):
                np.take(given[0][k], s, out=X[k])
        else:
            u, v, w = _squared_edges(pts, tri[s])
    elif floats_first:
        e01, e12, e02 = _squared_edges(pts, tri)
        lo, hi = _FLOAT_RANGE
        sure = np.ones(T, bool)
        sig = np.zeros(T, np.int64)
        for w, (u, v) in ((9, (e01, e12)), (3, (e01, e02)), (1, (e12, e02))):
            diff = u - v
            sure &= (np.abs(diff) > _FLOAT_MARGIN * (u + v)) & (u >= lo) & (u <= hi)
            sig += ((diff > 0).astype(np.int64) * 2) * w
        roles = _ROLES.reshape(27, 3)[sig].astype(np.int64)
        sure &= roles[:, 0] >= 0
        s = None if sure.all() else np.flatnonzero(sure)
        u, v, w = (e01, e12, e02) if s is None else (e01[s], e12[s], e02[s])
    if floats_first:
        if given is None or L < 1:
            m = np.maximum(u, v)
            n = np.minimum(u, v)
            X = np.empty((3, u.size))  # sorted: a > b > c
            np.maximum(m, w, out=X[0])
            np.maximum(np.minimum(m, w), n, out=X[1])
            np.minimum(n, w, out=X[2])
        if s is None:
            leaf = orbits.walk(X)
        elif s.size:
            leaf[s] = orbits.walk(X)
    d = np.flatnonzero(leaf < 0)
    exact = None
    if d.size and floats_first and L >= 1:  # the float pass's near ties, most of them at once
        d = _acute_by_level1_signs(pts, tri, d, orbits, leaf, roles)
    few = _few_exact(pts, tri, d) if 0 < d.size <= _FEW_LEFT else None
    if few is not None:  # a few left (exact ties: right angles …): their roles and tables from integers
        roles[d], trip = few
        index: dict = {}
        es = np.fromiter((index.setdefault(t, len(index)) for t in trip), np.int64, d.size)
        exact = _per_element_tables(_classes(list(index), L), np.arange(len(index)), L)
        leaf[d] = es + len(orbits.leaves)
        d = d[:0]
    if d.size:  # residues: ties, right angles, near-equal edges
        sub = tri[d]
        X, ok, top, res = _edges_and_residues(pts, sub, L)
        rd = _exact_roles(pts, sub, X, top, res, ok)
        roles[d] = rd
        ld = np.full(d.size, -1, np.int64)
        r = np.flatnonzero(ok)  # else the floats under- or overflowed: their bounds prove nothing
        if r.size:
            rr = rd[r]
            cols = np.stack([_EDGE_OF[rr[:, 0], rr[:, 1]], _EDGE_OF[rr[:, 0], rr[:, 2]], _EDGE_OF[rr[:, 1], rr[:, 2]]])
            R0, R1, scale = _take_res(res, r) if r.size < d.size else res
            Xs = np.take_along_axis(np.take(X, r, axis=1), cols, 0)
            rs = (np.take_along_axis(R0, cols, 0), None if R1 is None else np.take_along_axis(R1, cols, 0), scale)
            if L >= 1:  # the elements whose class 1 is (d, b, c) and new, ties or not, at once
                lr, rest = _acute_leaves(orbits, Xs, rs)
                ld[r] = lr
                if rest.size:
                    ld[r[rest]] = orbits.walk(np.take(Xs, rest, axis=1), _take_res(rs, rest))
            else:
                ld[r] = orbits.walk(Xs, rs)
        leaf[d] = ld
        e = d[ld < 0]
        if e.size:  # from the exact triples, one leaf per distinct triple
            index: dict = {}
            es = np.fromiter((index.setdefault(triple_of(int(k)), len(index)) for k in e), np.int64, e.size)
            exact = _per_element_tables(_classes(list(index), L), np.arange(len(index)), L)
            leaf[e] = es + len(orbits.leaves)
    tabs = orbits.tables()
    if exact is None:
        return roles, _Leaves(leaf, tabs.count, tabs.nx, tabs.ra, tabs.rb)
    G = len(orbits.leaves)
    return roles, _Leaves(leaf, *(np.concatenate([t[:G], x, t[G:]])
                                  for t, x in zip((tabs.count, tabs.nx, tabs.ra, tabs.rb), exact)))


#: the level-1 forms of the sorted squared edges (a, b, c), d = 2(b + c) - a: d - b, d - c, b - c, d - a
_L1_FORMS = ((-1, 1, 2), (-1, 2, 1), (0, 1, -1), (-2, 2, 2))


def _sign_code_tables():
    """By the sign code ``sc = 9·s0 + 3·s1 + s2 + 13`` of the role comparisons (``e01 - e12``,
    ``e01 - e02``, ``e12 - e02``): the columns of ``(a, b, c)`` among ``(e01, e12, e02)`` and the roles'
    part of the level-1 face code; by the code of ``d - b, d - c, b - c``: the middle children's part."""
    cols = np.zeros((27, 3), np.intp)
    rc = np.full(27, -(1 << 20), np.int64)
    ab = np.full(27, -(1 << 20), np.int64)
    for sc in range(27):
        r = _ROLES.reshape(27, 3)[sc]
        if r[0] >= 0:
            cols[sc] = _EDGE_OF[r[0], r[1]], _EDGE_OF[r[0], r[2]], _EDGE_OF[r[1], r[2]]
            rc[sc] = _perm_code(r) * 81
        smb, smc, sbc = sc // 9 - 1, sc // 3 % 3 - 1, sc % 3 - 1
        ra, rb = _ROLES[smb + 1, smc + 1, sbc + 1], _ROLES[smc + 1, smb + 1, 1 - sbc]
        if ra[0] >= 0 and rb[0] >= 0:
            ab[sc] = _perm_code(ra) * 9 + _perm_code(rb)
    return cols, rc, ab


_SC_COLS, _SC_RC, _SC_AB = _sign_code_tables()
#: the level-1 forms of the sorted squared edges (a, b, c), d = 2(b + c) - a: d - b, d - c, b - c, d - a
_L1_FORMS = ((-1, 1, 2), (-1, 2, 1), (0, 1, -1), (-2, 2, 2))


@np.errstate(all="ignore")
def _level1_undecided(pts, tri, triple_of):
    """``(code, nx0)`` of the elements ``tri`` that :func:`_level1_by_floats` left: their level-1
    face-table code and the class after class 0 (1 new, 0 back to class 0), in two passes of forms
    (:func:`_prove`, floats or residues): the role comparisons, then the four forms
    :data:`_L1_FORMS` of the sorted squared edges (class 1 = sort(b, c, d) is class 0 exactly when
    ``d = a``); the rows neither proves from their exact roles and triples (``triple_of(i)``, the
    per-shape reference :func:`_classes`)."""
    X, ok, top, res = _edges_and_residues(pts, tri, 1)
    R0, R1, scale = res
    sc, up = _role_signs(X, top, res)
    ok &= ~up
    cols = np.take(_SC_COLS, sc, axis=0).T  # (3, n): the columns of a, b, c
    sg, up = _prove(_L1_FORMS, np.take_along_axis(X, cols, 0),
                    (np.take_along_axis(R0, cols, 0), None if R1 is None else np.take_along_axis(R1, cols, 0), scale))
    ok &= ~up.any(axis=0)
    c2 = sg[0] * 9
    c2 += sg[1] * 3
    c2 += sg[2]
    c2 += 13
    code = _SC_RC[sc] + _SC_AB[c2]
    nx0 = (sg[3] != 0).astype(np.int32)
    bad = np.flatnonzero(~ok)
    if bad.size:  # from the exact roles and triples, one table per distinct triple
        roles = element_roles(pts, tri[bad])
        index: dict = {}
        es = np.fromiter((index.setdefault(triple_of(int(k)), len(index)) for k in bad), np.int64, bad.size)
        _, nx, ra, rb = _per_element_tables(_classes(list(index), 1), es, 1)
        ra, rb = ra[:, 0], rb[:, 0]
        code[bad] = ((roles[:, 0] * 3 + roles[:, 1]) * 81 + (ra[:, 0] * 3 + ra[:, 1]) * 9
                     + rb[:, 0] * 3 + rb[:, 1])
        nx0[bad] = nx[:, 0]
    return code, nx0


def _level1_forms():
    """The forms of the unsorted squared edges ``(e01, e12, e02)`` that level 1 reads, all at once
    (no gathers by the roles): the role comparisons ``e01 - e12, e01 - e02, e12 - e02``, then
    ``b + 2c - a`` for every permutation ``(a, b, c)`` of the columns (``d - b``; ``d - c`` is the
    permutation ``(a, c, b)``), then ``b + c - a`` for each column ``a`` (``d - a``, halved); and by
    the role sign code, the rows of ``d - b, d - c, b - c, d - a`` (:data:`_L1_FORMS`) and the sign
    of ``b - c`` against its role row."""
    perms = list(itertools.permutations(range(3)))
    forms = list(_ROLE_FORMS)
    for a, b, c in perms:
        k = [0, 0, 0]
        k[a], k[b], k[c] = -1, 1, 2
        forms.append(tuple(k))
    for a in range(3):
        k = [1, 1, 1]
        k[a] = -1
        forms.append(tuple(k))
    role_row = {(0, 1): (0, 1), (1, 0): (0, -1), (0, 2): (1, 1), (2, 0): (1, -1), (1, 2): (2, 1), (2, 1): (2, -1)}
    rows = np.zeros((27, 4), np.intp)
    flip = np.ones(27, np.int8)
    for sc in range(27):
        a, b, c = (int(v) for v in _SC_COLS[sc])
        if _SC_RC[sc] < 0:
            continue
        r, f = role_row[(b, c)]
        rows[sc] = 3 + perms.index((a, b, c)), 3 + perms.index((a, c, b)), r, 9 + a
        flip[sc] = f
    return tuple(forms), rows, flip


_L1_ALL, _L1_ROWS, _L1_FLIP = _level1_forms()
#: the rows of :data:`_ACUTE_FORMS` among the twelve level-1 forms, by the role sign code (and their signs)
_AC_ROWS, _AC_FLIP = _acute_forms_rows()


@np.errstate(all="ignore")
def _residues_short(pts, tri, top, level: int):
    """``(res, fine)``: the residues of :func:`_residues` (the same values, the same rows modulo p)
    of the elements ``tri`` whose six coordinates on their grid (unit ``2^e0``, ``e0`` the exponent
    of the smallest nonzero one's last bit) are below 2^62: then ``x·2^-e0`` is that integer exactly
    (a product by a power of two, no rounding) as a float and as an int64; ``fine`` False for the
    others (their residues here are 0: not to be read)."""
    n = tri.shape[0]
    C = np.take(pts.T, tri.T, axis=1)  # (2, 3, n): x0, x1, x2 and y0, y1, y2, each a row
    # exponents from the bits: |x|'s bits ordered as |x| (finite floats), the biased exponent E the
    # top 11 (frexp's exponent E - 1022 for a normal x); 0 left out of the smallest
    B = C.view(np.int64) & np.int64(0x7FFF_FFFF_FFFF_FFFF)
    Eb = B.reshape(6, n).max(axis=0) >> 52
    B[B == 0] = np.iinfo(np.int64).max
    Es = B.reshape(6, n).min(axis=0) >> 52  # 2047: all six are 0
    fine = Eb - Es <= 9  # every |x|·2^-e0 < 2^(E_max - E_min + 53) <= 2^62
    fine &= (Es >= 62) & (Es < 2047)  # a normal smallest coordinate (q0 >= -960): 2^-e0 a finite float
    e0 = np.where(fine, Es - 1075, 0)  # q0 - 53
    f = ((1023 - e0) << 52).view(np.float64)  # 2^-e0 (its bits)
    f[~fine] = 0.0  # (the others' residues 0: not read)
    C *= f  # exact: a power of two, every product an integer below 2^62
    Xi = C.astype(np.int64)
    R = Xi.view(np.uint64)
    R0 = np.empty((3, n), np.uint64)
    for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
        dx = R[0, w] - R[0, u]
        dx *= dx
        dy = R[1, w] - R[1, u]
        dy *= dy
        np.add(dx, dy, out=R0[col])  # wrapping: exact modulo 2^64
    scale = e0 * -2
    R1 = None
    tg = top * f  # the largest squared edge in grid units (f² exact unless it overflows: then inf, big)
    tg *= f
    tg *= 5.0**level * 2.0**-45
    big = np.flatnonzero(~(tg < 2.0**61) & fine)  # as _residues
    if big.size:
        R1 = np.full((3, n), -1, np.int64)
        rp = np.take(Xi, big, axis=2) % _P
        for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
            dx, dy = rp[0, w] - rp[0, u], rp[1, w] - rp[1, u]  # in (-p, p)
            R1[col, big] = (dx * dx % _P + dy * dy % _P) % _P
    return (R0, R1, scale), fine


#: the twelve level-1 forms' coefficients ``(12, 3)`` as floats, with ``_FORM_REL·|k|_1`` (each ``|k|_1 <= 4``)
_L1_KF = np.array(_L1_ALL, np.float64)
_L1_REL = np.abs(_L1_KF).sum(axis=1)[:, None] * _FORM_REL
assert _L1_REL.max() <= 4 * _FORM_REL
#: a row's largest float squared edge in units of its grid below this: every form the floats leave
#: (``|v| <= S``, ``S <= 2^-47·top``; the form within ``2^-48·top`` of ``v``) is below
#: ``2^-46·2^107 = 2^61`` units, its residue modulo 2^64 read as signed is the form itself; above it
#: each form's own bound (:data:`_L1_ERR`) is checked
_L1_GRID_TOP = 2.0**107
#: each level-1 form's float error bound per unit of the largest squared edge: ``7.01u·|k|_1`` (the
#: inputs' ``4.001u`` and the evaluation's ``γ_2``, relative to ``S = Σ|k_i|·x_i <= |k|_1·top``)
_L1_ERR = np.abs(_L1_KF).sum(axis=1)[:, None] * (7.01 * 2.0**-53)


@np.errstate(all="ignore")
def _level1_undecided_fast(pts, tri, triple_of, X=None):
    """:func:`_level1_undecided` (the same codes), in one pass of forms over every row at once: the
    12 forms :data:`_L1_ALL` of the unsorted squared edges ``X (3, n)`` (None: computed), each sign
    the float's where ``|v| > S`` (:func:`_prove`'s bound) and else the form's residue modulo 2^64
    read as signed, of the squared edges on the row's grid (:func:`_residues_short`'s, here from
    the corners of one gather): exact wherever the row's coordinates are integers below 2^62 on
    its grid and its largest squared edge below :data:`_L1_GRID_TOP` units (then every form the
    floats leave is below 2^61 units), or above it where each such form's own bound is below 2^63
    units (a near tie's up to ~2^111 units).  The four level-1 signs then read by the role sign
    code.  The other rows (floats out of range, coordinates too far apart for int64 on their grid,
    a form's bound past 2^63 units) by :func:`_level1_undecided_mod` (residues modulo p too, then
    the reference path)."""
    n = tri.shape[0]
    sg, ok, X = _level1_signs(pts, tri, X)
    code, nx0 = _level1_codes(sg)
    rest = np.flatnonzero(~ok)
    if rest.size:
        code[rest], nx0[rest] = _level1_undecided_mod(pts, tri[rest], lambda i: triple_of(int(rest[i])),
                                                      np.take(X, rest, axis=1))
    return code, nx0


@np.errstate(all="ignore")
def _level1_signs(pts, tri, X=None):
    """``(sg, ok, X)``: the signs ``sg (12, n)`` (int8) of the forms :data:`_L1_ALL` of the unsorted
    squared edges of the elements ``tri``, exact where ``ok`` (:func:`_level1_undecided_fast`'s
    pass: the float's sign where it is proved, else the residue's modulo 2^64 on the row's grid), and
    the float squared edges ``X (3, n)`` (e01, e12, e02; None given: computed here)."""
    n = tri.shape[0]
    C = np.take(pts if pts.shape[1] == 2 else pts[:, :2], tri.T, axis=0)  # (3, n, 2): the corners
    if X is None:  # (from these corners: _squared_edges's, bit for bit)
        d = np.empty_like(C)
        np.subtract(C[1:], C[:2], out=d[:2])
        np.subtract(C[2], C[0], out=d[2])
        d *= d
        X = np.add(d[:, :, 0], d[:, :, 1])
        del d
    lo, hi = _FLOAT_RANGE
    top = X.max(axis=0)  # (nan: nan, refused below)
    ok = X.min(axis=0) >= lo
    ok &= top <= hi
    # the grid (as _residues_short): e0 the exponent of the last bit of the smallest nonzero |x|
    B = C.view(np.int64) & np.int64(0x7FFF_FFFF_FFFF_FFFF)  # |x|'s bits, ordered as |x|
    m = np.maximum(B[0], B[1])
    np.maximum(m, B[2], out=m)
    Eb = np.maximum(m[:, 0], m[:, 1])
    Eb >>= 52  # the largest's biased exponent
    Bu = B.view(np.uint64)
    Bu -= np.uint64(1)  # 0 becomes the largest: left out of the smallest (all six 0: 0 below)
    mu = m.view(np.uint64)
    np.minimum(Bu[0], Bu[1], out=mu)
    np.minimum(mu, Bu[2], out=mu)
    Es = np.minimum(mu[:, 0], mu[:, 1])
    Es += np.uint64(1)
    Es >>= np.uint64(52)
    Es = Es.view(np.int64)  # the smallest nonzero one's biased exponent (subnormal or all 0: 0)
    fine = Eb - Es <= 9  # every |x|·2^-e0 < 2^62
    fine &= Es >= 62  # 2^-e0 a finite float
    fine &= Eb < 2047
    ok &= fine
    np.maximum(Es, 62, out=Es)
    f = ((2098 - Es) << 52).view(np.float64)  # 2^-e0, e0 = E_s - 1075 (the last bit of the smallest)
    f *= fine  # (the others 0: not read)
    tg = top * f  # the largest squared edge in grid units (exact: products by powers of two)
    tg *= f
    C.reshape(3, 2 * n)[:] *= np.repeat(f, 2)  # exact: every product an integer below 2^62
    Xi = C.astype(np.int64)
    R = Xi.view(np.uint64)
    D = np.empty((3, n, 2), np.uint64)
    np.subtract(R[1:], R[:2], out=D[:2])  # (01, 12) of both coordinates
    np.subtract(R[2], R[0], out=D[2])  # (02)
    D *= D  # wrapping: exact modulo 2^64
    R0 = np.add(D[:, :, 0], D[:, :, 1])  # (3, n): e01, e12, e02 on the grid modulo 2^64
    F = _level1_forms_of(R0, np.empty((12, n), np.uint64)).view(np.int64)  # the forms modulo 2^64
    v = _level1_forms_of(X, np.empty((12, n)))  # and by floats
    S = np.multiply(_L1_REL, top)
    proved = np.abs(v) > S
    sg = np.greater(F, 0).view(np.int8) - np.less(F, 0).view(np.int8)  # the residues read as signed
    np.copyto(sg, np.greater(v, 0).view(np.int8) - np.less(v, 0).view(np.int8), where=proved)
    big = np.flatnonzero(~(tg < _L1_GRID_TOP) & ok)
    if big.size:  # each form the floats leave within 2^63 units: its bound (|v| + 7.01u·|k|_1·top)·2^-2e0
        bound = np.abs(v[:, big])
        bound += _L1_ERR * top[big]
        bound *= f[big]
        bound *= f[big]
        far = ~(bound < 2.0**63 * (1 - 2.0**-40)) & ~proved[:, big]
        ok[big[far.any(axis=0)]] = False
    return sg, ok, X


def _level1_forms_of(X, out):
    """The forms :data:`_L1_ALL` of the rows of ``X (3, n)`` into ``out (12, n)`` (floats: each form
    an inner product of its three terms, in some order; uint64: modulo 2^64), with the role
    differences, ``2·X`` and the pair sums shared: 16 passes over ``n`` columns."""
    x0, x1, x2 = X
    d01, d02, d12 = out[0], out[1], out[2]
    np.subtract(x0, x1, out=d01)
    np.subtract(x0, x2, out=d02)
    np.subtract(x1, x2, out=d12)
    t0, t1, t2 = np.add(X, X)  # 2·x (exact)
    np.subtract(t2, d01, out=out[3])  # -x0 + x1 + 2x2
    np.subtract(t1, d02, out=out[4])  # -x0 + 2x1 + x2
    np.add(d01, t2, out=out[5])  # x0 - x1 + 2x2
    np.subtract(t0, d12, out=out[6])  # 2x0 - x1 + x2
    np.add(d02, t1, out=out[7])  # x0 + 2x1 - x2
    np.add(d12, t0, out=out[8])  # 2x0 + x1 - x2
    np.add(x1, x2, out=out[9])
    out[9] -= x0  # -x0 + x1 + x2
    np.add(x0, x2, out=out[10])
    out[10] -= x1  # x0 - x1 + x2
    np.add(x0, x1, out=out[11])
    out[11] -= x2  # x0 + x1 - x2
    return out


def _sign_rows(sg, rows):
    """``(sc, picked)``: per column of the signs ``sg (12, n)`` of the forms :data:`_L1_ALL`, the
    code ``sc`` of its first three signs (``9·s0 + 3·s1 + s2 + 13``, 0 … 26) and the signs of the
    rows ``rows[sc]`` names (``rows (27, k)``: ``picked (k, n)``)."""
    n = sg.shape[1]
    sc = sg[0].astype(np.intp) * 9
    sc += sg[1] * 3
    sc += sg[2]
    sc += 13
    at = np.take(rows, sc, axis=0).T * n  # (k, n): flat positions in sg
    at += np.arange(n)
    return sc, np.take(sg.reshape(-1), at)


def _level1_codes(sg):
    """``(code, nx0)`` from the exact signs ``sg (12, n)`` of the forms :data:`_L1_ALL`."""
    sc, s4 = _sign_rows(sg, _L1_ROWS)  # (4, n)
    s4[2] *= np.take(_L1_FLIP, sc)
    c2 = s4[0] * 9
    c2 += s4[1] * 3
    c2 += s4[2]
    c2 += 13
    return np.take(_SC_RC, sc) + np.take(_SC_AB, c2), (s4[3] != 0).astype(np.int32)


@np.errstate(all="ignore")
def _level1_undecided_mod(pts, tri, triple_of, X=None):
    """:func:`_level1_undecided` (the same codes), in one pass of forms: the 12 forms
    :data:`_L1_ALL` of the unsorted squared edges ``X (3, n)`` (None: computed) proved by floats or
    by their residues modulo 2^64 and p (:func:`_residues_short`, each form's own bound), the four
    level-1 signs then read by the role sign code; the rows this leaves (coordinates too far apart
    for int64, floats out of range, a bound past 2^93 grid units) by :func:`_level1_undecided`."""
    n = tri.shape[0]
    if X is None:
        X = np.stack(_squared_edges(pts, tri))
    lo, hi = _FLOAT_RANGE
    ok = ((X >= lo) & (X <= hi)).all(axis=0)
    top = np.maximum(np.maximum(X[0], X[1]), X[2])
    res, fine = _residues_short(pts, tri, top, 1)
    ok &= fine
    sg, up = _prove(_L1_ALL, X, res, top=top)
    sc = sg[0] * 9
    sc += sg[1] * 3
    sc += sg[2]
    sc += 13
    ok &= ~(up[0] | up[1] | up[2])
    at = np.take(_L1_ROWS, sc, axis=0).T * n  # (4, n): flat positions in sg
    at += np.arange(n)
    s4 = np.take(sg.reshape(-1), at)
    ok &= ~np.take(up.reshape(-1), at).any(axis=0)
    s4[2] *= np.take(_L1_FLIP, sc)
    c2 = s4[0] * 9
    c2 += s4[1] * 3
    c2 += s4[2]
    c2 += 13
    code = np.take(_SC_RC, sc) + np.take(_SC_AB, c2)
    nx0 = (s4[3] != 0).astype(np.int32)
    bad = np.flatnonzero(~ok)
    if bad.size:  # the reference path
        code[bad], nx0[bad] = _level1_undecided(pts, tri[bad], lambda i: triple_of(int(bad[i])))
    return code, nx0


#: output faces from which :func:`refine_trimesh` runs with numpy's huge-page advice off: alternated in
#: fresh processes here, 1 M elements to level 2 (16 M faces) took 1.14-1.23 s cold on small pages
#: against 1.58-2.47 s with the advice (warm about the same), while below (100 k to level 2, 1 M to
#: level 1: 1.6 M and 4.0 M faces) the advice was 5-15 % faster warm and as fast or faster cold
SMALL_PAGES_FACES = 1 << 22


def refine_trimesh(mesh, level: int, *, report=None, max_bytes: int | None = None) -> RefinedTriMesh:
    """The uniform 4T-LE refinement of every element of ``mesh`` (a checked
    :class:`~fourtle.io.mesh_read.TriMesh`) to ``level``: ``T·4^level`` faces, conforming.

    ``report``: a :class:`~fourtle.core.mesh_analysis.MeshReport` of this mesh, whose distinct
    shapes and element grouping are then reused.  Raises :class:`LevelTooLargeError` before any
    work when the result would not fit in the memory budget.  From :data:`SMALL_PAGES_FACES` output
    faces numpy's arrays are on small pages while it runs (:func:`fourtle.core.mesh_fast.small_pages`).
    """
    keep_freed_memory()
    L = limits.check_level(level, "The mesh level", limits.MAX_MESH_LEVEL)  # (a bad level: its error at once)
    big = len(mesh.triangles) << (2 * L) >= SMALL_PAGES_FACES
    with small_pages() if big else contextlib.nullcontext():
        return _refine_trimesh(mesh, L, report, max_bytes)


def _refine_trimesh(mesh, level: int, report, max_bytes) -> RefinedTriMesh:
    tri = np.asarray(mesh.triangles, dtype=np.int64)
    pts = np.asarray(mesh.points, dtype=np.float64)
    T, V = tri.shape[0], pts.shape[0]
    L = check_level(T, level, max_bytes)
    if report is not None and report.n_elements != T:
        raise MeshError(f"The report is of a mesh of {report.n_elements:,} elements, not of this one ({T:,}).")
    if report is not None and not report.describes(mesh):
        report = None  # another mesh's report (as many elements, other shapes maybe): not taken
    if report is not None:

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

    # eid: at level 1 each element edge's midpoint number (V + e for edge e), above it the number of
    # the point before its first (V - 1 + e·(2^L - 1)); at level 0 the edge numbers (unused)
    edge_u, edge_w, eid, edges = _edge_numbers(tri, V, *((V, 1) if L == 1 else (V - 1, (1 << L) - 1) if L else (0, 1)))
    if L == 1:  # the faces from one table, by floats; the undecided elements as below
        code = np.empty(T, np.int64)
        sure = np.empty(T, bool)
        given = _sorted_edges(mesh, T)
        if given is not None:  # the squared edges from_arrays sorted (and their order)
            (La, Lb, Lc), order = given
            for c in range(0, T, _CHUNK):  # blocks that stay in the cache
                b = slice(c, c + _CHUNK)
                code[b], sure[b] = _level1_by_sorted(La[b], Lb[b], Lc[b], order[b])
            X = None
        else:
            X = np.empty((3, T))  # the squared edges, kept for the undecided elements
            for c in range(0, T, _CHUNK):
                code[c:c + _CHUNK], sure[c:c + _CHUNK] = _level1_by_floats(pts, tri[c:c + _CHUNK], X=X[:, c:c + _CHUNK])
        nx0 = np.ones(T, np.int32)
        u = np.flatnonzero(~sure)
        if u.size:
            tu = np.take(tri, u, axis=0)
            code[u], nx0[u] = _level1_undecided_fast(pts, tu, lambda i: triple_of(int(u[i])),
                                                     None if X is None else np.take(X, u, axis=1))
        del X
    else:
        roles, leaves = _element_tables(pts, tri, L, triple_of, given=_sorted_edges(mesh, T))

    g = _grid(L)
    n, w = g.n, g.w
    E = edge_u.size
    ii, jj = g.ii, g.jj
    kk = n - ii - jj
    inner = np.flatnonzero((ii > 0) & (jj > 0) & (kk > 0))
    nI = inner.size
    base = V + E * (n - 1)

    # ---- points: the mesh's, then n - 1 on every edge, then the inner ones of every element
    # (in blocks: the gathers and products stay in the cache, only the points are fresh memory;
    # one point of every edge or element per operation: long loops over the block, whose strided
    # writes numpy does not reorder)
    points = np.empty((base + T * nI, 2), np.float64)
    points[:V] = pts
    if n == 2:  # the midpoints: both coordinates in each operation (one long row), in blocks
        for c0 in range(0, E, 4 * _CHUNK):
            c1 = min(E, c0 + 4 * _CHUNK)
            pm = points[V + c0:V + c1]
            np.multiply(np.take(pts, edge_w[c0:c1], axis=0), 0.5, out=pm)
            pm += np.take(pts, edge_u[c0:c1], axis=0) * 0.5  # (the products and the sum of the general case)
    elif n > 1:
        s = np.arange(1, n, dtype=np.int64) / n
        pe = points[V:base].reshape(E, n - 1, 2)
        B = 2 * _CHUNK
        tmp = np.empty(min(B, E))
        for c0 in range(0, E, B):
            c1 = min(E, c0 + B)
            t = tmp[:c1 - c0]
            pw, pu = np.take(pts, edge_w[c0:c1], axis=0), np.take(pts, edge_u[c0:c1], axis=0)  # both coordinates
            for c in range(2):
                if n - 1 > 16:  # long enough rows
                    o = pe[c0:c1, :, c]
                    np.multiply(pw[:, c, None], s, out=o)
                    o += pu[:, c, None] * (1.0 - s)
                    continue
                for f, sf in enumerate(s.tolist()):
                    o = pe[c0:c1, f, c]
                    np.multiply(pw[:, c], sf, out=o)
                    np.multiply(pu[:, c], 1.0 - sf, out=t)
                    o += t
            del pw, pu  # (before the next block's: one block's gathers alive at a time)
        del tmp, t  # (the temporaries freed as soon as done: the faces take their memory, not fresh pages)
    if nI:
        si, ti = ii[inner] / n, jj[inner] / n
        wi = (1.0 - si) - ti
        pin = points[base:].reshape(T, nI, 2)
        B = 2 * _CHUNK
        tmp = np.empty(min(B, T))
        for c0 in range(0, T, B):
            c1 = min(T, c0 + B)
            t = tmp[:c1 - c0]
            p3 = np.take(pts, tri[c0:c1], axis=0)  # (k, 3, 2): the corners, both coordinates in one gather
            for c in range(2):
                v0, v1, v2 = p3[:, 0, c], p3[:, 1, c], p3[:, 2, c]
                if nI > 32:  # long enough rows
                    o = pin[c0:c1, :, c]
                    np.multiply(si, v1[:, None], out=o)
                    o += ti * v2[:, None]
                    o += wi * v0[:, None]
                    continue
                for i in range(nI):
                    o = pin[c0:c1, i, c]  # a view: written in place
                    np.multiply(v1, si[i], out=o)
                    np.multiply(v2, ti[i], out=t)
                    o += t
                    np.multiply(v0, wi[i], out=t)
                    o += t
            del p3, v0, v1, v2
        del tmp, t

    if L == 0:
        out = tri[np.arange(T)[:, None], roles]
        cls = np.zeros(T, np.int32)
    elif L == 1:
        # the faces (P, M, A), (M, Q, B) and the middle children (M, X, A), (M, X, B) in their
        # roles, as the descent makes them: one gather of (v0, v1, v2, m01, m02, m12) by the table
        # in blocks: the temporaries stay in the cache, only the output is fresh memory
        out = np.empty((T, 12), np.int64)
        B = min(T, max(1, _CHUNK >> 3))  # (2048 elements: the 12·B indices stay in the L2 cache, 2x faster than 16 384)
        local = np.empty((6, B), np.int64)  # point-major: point j of element row i at j·B + i
        faces = _L1_FACES_2048 if B == 2048 else _L1_FACES * B
        offsets = np.arange(B, dtype=np.int64)[:, None]
        for c in range(0, T, B):
            k = min(B, T - c)
            local[:3, :k] = tri[c:c + k].T
            local[3:, :k] = eid[c:c + k].T
            idx = np.take(faces, code[c:c + k], axis=0)
            idx += offsets[:k]
            # (mode 'wrap': numpy buffers ``out`` in mode 'raise'; the indices are in range)
            np.take(local.reshape(-1), idx, out=out[c:c + k], mode="wrap")
        # (the temporaries freed first: the classes and the element numbers take their memory, not
        # fresh pages)
        del local, idx, faces, offsets, eid, code
        cls = np.zeros((T, 4), np.int32)
        cls[:, 2] = nx0
        cls[:, 3] = nx0
        cls = cls.reshape(-1)
    else:
        # ---- global numbering of every grid point of every element: gmap[t, column], the columns
        # in blocks (corners v0, v1, v2; the points of edges (v0, v1), (v0, v2), (v1, v2); the inner
        # points), each block written as one slice; col[grid id] = the column of a grid point
        gid = ii * w + jj  # grid id of each compact point
        W = w * w
        edge_sel = (((jj == 0) & (ii > 0) & (ii < n), ii), ((ii == 0) & (jj > 0) & (jj < n), jj),
                    ((kk == 0) & (ii > 0) & (jj > 0), jj))
        order = [np.flatnonzero((ii == 0) & (jj == 0)), np.flatnonzero(ii == n), np.flatnonzero(jj == n)]
        order += [np.flatnonzero(sel) for sel, _ in edge_sel] + [inner]
        order = np.concatenate(order)
        nP = order.size
        col = np.zeros(W, np.intp)
        col[gid[order]] = np.arange(nP)
        fracs = np.stack([f[np.flatnonzero(sel)] for sel, f in edge_sel])  # (3, n - 1)

        def fill(gm, c0, c1):
            """``gmap`` rows ``c0 … c1 - 1`` into the columns of ``gm (nP, c1 - c0)`` (point-major: every
            write a long row): each element's grid points' numbers."""
            tb = tri[c0:c1].T
            gm[:3] = tb
            # fractions are counted from the edge's first end: from its lower-numbered end unless
            # that one is the higher (the edge's points are numbered from its lower end)
            flip = np.take(tb, [0, 0, 1], axis=0) > np.take(tb, [1, 2, 2], axis=0)  # (3, k)
            start = flip * n
            start += eid[c0:c1].T
            step = 1 - 2 * flip.astype(np.int64)
            blk = gm[3:3 + 3 * (n - 1)].reshape(3, n - 1, -1)
            np.multiply(step[:, None, :], fracs[:, :, None], out=blk)
            blk += start[:, None, :]
            np.add(base + np.arange(c0, c1, dtype=np.int64) * nI, np.arange(nI)[:, None], out=gm[3 + 3 * (n - 1):])

        # ---- descent on the grid ids (faces element-major)
        dt = np.intp  # numpy gathers fastest with intp indices (int32 ones are converted on every gather)
        corner = np.array([0, n * w, n], dt)
        if L <= _TEMPLATE_LEVEL:
            # elements whose roles and orbit tables agree have the same faces on their grids: descend
            # once per such topology (a few hundred at most), then map every element's copy
            # (leaf, roles) fixes the faces: number the pairs present (a table, no sort)
            key = leaves.leaf * 27
            key += roles @ np.array([9, 3, 1])
            K = leaves.count.size * 27
            seen = np.zeros(K, np.int64)
            seen[key] = 1
            slot = np.cumsum(seen)
            slot -= 1
            inv = slot[key]
            rep = np.empty(int(slot[-1]) + 1, np.int64)
            rep[inv] = np.arange(T)
            lr = leaves.leaf[rep]
            classes = _classes_of_elements(leaves.count[lr], leaves.nx[lr], leaves.ra[lr], leaves.rb[lr], L)
            tfaces, tG = _descend(*(corner[roles[rep, k]][:, None] for k in range(3)),
                                  classes.first.astype(np.int32)[:, None], classes, L, dt)
            tj = classes.j[tG]  # (R, 4^L) class index of each template face
            tl = col[tfaces]  # (R, 4^L, 3) columns of gmap
            # each element's copy gathered in blocks: the index temporaries stay in the cache,
            # only the output is fresh memory
            out = np.empty((T, 4**L, 3), np.int64)
            B = min(T, max(1, 4 * _CHUNK >> 2 * L))
            offsets = np.arange(B, dtype=dt)[:, None, None]
            gmap = np.empty((nP, B), np.int64)  # point-major: grid point j of element row i at j·B + i
            tl *= B
            for c in range(0, T, B):
                k = min(B, T - c)
                fill(gmap[:, :k], c, c + k)
                loc = np.take(tl, inv[c:c + k], axis=0)
                loc += offsets[:k]
                np.take(gmap.reshape(-1), loc, out=out[c:c + k], mode="wrap")  # (unbuffered, as above)
            del loc, gmap, tl  # (first: the classes and the element numbers take their memory)
            cls = np.take(tj, inv, axis=0).ravel()
        else:  # the descent's ids t·W + grid id look the points up in a map by grid id
            gmap = np.empty((nP, T), np.int64)
            fill(gmap, 0, T)
            gmap = gmap.T
            flat = np.empty((T, W), np.int64)
            flat[:, gid[order]] = gmap
            flat = flat.reshape(-1)
            del gmap
            classes = _classes_of_elements(*leaves.tables(), L)
            offset = (np.arange(T, dtype=dt) * dt(W))[:, None]
            out, G = _descend(*(corner[roles[:, k]][:, None] + offset for k in range(3)),
                              classes.first.astype(np.int32)[:, None], classes, L, dt, flat)
            cls = classes.j[G].ravel()

    element = np.repeat(np.arange(T, dtype=np.int64), 4**L)

    def shape_tables():
        element_shape, t0s = exact_shapes()
        exact = _classes(t0s, L)
        return exact.shape[np.repeat(exact.first[element_shape], 4**L) + cls], exact.shapes

    return RefinedTriMesh(
        points=points, triangles=out.reshape(-1, 3), element=element,
        cls=cls, level=L, element_ids=np.asarray(mesh.element_ids), edges=edges,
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
