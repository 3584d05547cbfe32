"""What iterated 4T-LE does to every element of a mesh and to the whole mesh, without refining it
(SPEC §7, issue 10).

* Each element's squared edges are exact integers: every float coordinate is ``n·2^k`` with ``n``
  an integer, so on the grid of the smallest ``2^k`` of the mesh all coordinates are integers and
  so are the squared edges (SPEC §2).  Divided by their gcd and sorted they are the element's
  reduced triple, the same triple :meth:`Triangle.from_vertices` gives for that element.
* Elements with equal triples are similar and share one orbit (:func:`orbit.compute_orbit`).
* The mesh at level ``m`` holds, for each element and class ``j`` of its orbit, ``counts_at(m)[j]``
  triangles of that class: the level statistics are sums of exact integers times per-class angles.

Within one orbit every triple has the same area (SPEC §2), so the smallest angles of its classes
are compared exactly (:func:`exact.compare_smallest_angles`: the larger ``a + b - c``, the smaller
the angle).  Angles shown are floats from the exact triples; a histogram bin is chosen from the
angle in degrees rounded to 1e-9° (so a class of exactly 30° is in the bin that starts at 30°).

How it is fast and still exact (a 63 000-element gmsh mesh: ~0.3 s, any level after in ~2 ms):

* the orbits of all distinct shapes are stepped together on numpy object arrays of Python ints
  (the squared edges of real meshes have ~100-200 bits: no int64), with Theorem 3's endings
  recognised exactly (:func:`_orbits`); an acute shape ends after one step, an obtuse one after
  its obtuse run, the last few long orbits go one at a time, very long ones to
  :func:`orbit.compute_orbit`;
* the orbit's extremes (smallest smallest angle, records per level …) come from the exact rank of
  ``a + b - c`` within its orbit (:func:`_dense_ranks`: floats sort, integers break float ties);
* angles are computed on arrays exactly as :func:`exact.angles` computes them (the same floats);
* the counts at level ``m`` depend only on the class index, the cycle start and the cycle length
  (the closed form of :func:`counts.counts_at`): every class gets a *count id* and the level-``m``
  histogram is ``Σ_id count(id, m) · W[id, bin]`` with ``W`` the element weights per id and bin,
  made once (:class:`_Tables`).

A mesh read from float points (``read_mesh``, ``from_arrays``) takes :mod:`.mesh_fast` instead:
every decision above taken by floats where an error bound proves it, the integers only where it
cannot (similar elements, ties, right angles, needles, angles on bin edges), the exact angles and
triples of every class made only when read (issue 20: ~4-5× faster, a third of the memory).
:func:`analyze_mesh_exact` is the object-array path (meshes given with exact triples, and the
reference of tests/core/test_report_fast.py).

:func:`_reference_analyze_mesh` is the first, shape-by-shape implementation; the tests check that
the two agree field by field, floats bit for bit.
"""

from __future__ import annotations

import csv
import io
import json
import math
from bisect import bisect_right
import operator
import weakref
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from fractions import Fraction

import numpy as np

from . import exact
from .counts import counts_at
from .errors import FourtleError, MeshError
from .limits import check_level
from .orbit import ClassSequence, Orbit, compute_orbit
from .partition import f, f_arrays

#: default histogram bins of the smallest angle (degrees) and of the largest angle
SMALLEST_BINS = tuple(range(0, 61, 5))
LARGEST_BINS = tuple(range(60, 181, 10))
#: the highest level the mesh report computes (exact counts of 4^1000-triangle meshes)
MAX_MESH_LEVEL = 1000


def _grouped(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def grid(values: np.ndarray) -> tuple[list[int], int]:
    """``(n, kmin)``: Python integers ``n_i`` with ``values_i = n_i · 2^kmin`` exactly, one ``kmin``
    for all (the coarsest such grid; ``kmin = 0`` when every value is 0)."""
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    m, e = np.frexp(v)  # v = m·2^e, 0.5 <= |m| < 1 (also for subnormals)
    M = np.ldexp(m, 53).astype(np.int64)  # exact: a float has 53 significant bits
    k = e.astype(np.int64) - 53
    nz = M != 0
    if not nz.any():
        return [0] * v.size, 0
    a = np.abs(M[nz])
    tz = np.log2((a & -a).astype(np.float64)).astype(np.int64)  # trailing zero bits (exact)
    kmin = int((k[nz] + tz).min())
    out = []
    for n, s in zip(M.tolist(), (k - kmin).tolist()):
        out.append(n << s if s >= 0 else n >> -s)  # n >> -s drops only zero bits
    return out, kmin


def _grid_integers(values: np.ndarray) -> list[int]:
    """The integers of :func:`grid` (values ``n_i · 2^kmin``)."""
    return grid(values)[0]


def _grid_objects(values: np.ndarray) -> np.ndarray:
    """The integers of :func:`grid` as an object array of Python ints."""
    return grid_objects(values)[0]


def grid_objects(values: np.ndarray) -> tuple[np.ndarray, int]:
    """:func:`grid` as ``(object array of Python ints, kmin)``, vectorized: each value's 53-bit
    significand without its trailing zero bits, shifted left onto the common grid."""
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    m, e = np.frexp(v)
    M = np.ldexp(m, 53).astype(np.int64)
    k = e.astype(np.int64) - 53
    nz = M != 0
    out = np.zeros(v.size, dtype=object)
    if not nz.any():
        return out, 0
    a = np.abs(M[nz])
    tz = np.zeros(v.size, dtype=np.int64)
    tz[nz] = np.log2((a & -a).astype(np.float64)).astype(np.int64)
    kmin = int((k[nz] + tz[nz]).min())
    out[:] = (M >> tz).tolist()  # exact: drops zero bits only
    return out << np.where(nz, k + tz - kmin, 0), kmin  # every shift >= 0 (a zero stays 0)


#: Shewchuk's first-stage error bound of orient2d, and a relative bound (with room) for a float
#: squared length ``dx² + dy²`` of float differences (each of the 4 roundings ≤ 2^-53 relative)
_CCW_BOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53
_LEN_REL = 2.0**-48
#: differences trusted by the float filters: 0 or of a size whose products neither overflow nor
#: leave the normal range
_SAFE_LO, _SAFE_HI = 2.0**-480, 2.0**480


def element_triples(points: np.ndarray, triangles: np.ndarray) -> tuple[list, list]:
    """Reduced sorted exact squared edges of every triangle, and the degenerate ones.

    Returns ``(triples, degenerate)``: ``triples[e]`` is ``(a, b, c)`` with ``a >= b >= c`` and
    ``gcd = 1`` (``None`` for a degenerate element), ``degenerate`` the ``(e, reason)`` pairs.

    The squared edges are exact Python integers on the mesh's grid (object arrays); the two
    decisions, collinear or not and the order of the three edges, are taken by floats where an
    error bound proves them (orient2d's first stage; squared lengths apart by more than their
    rounding) and by the integers only for the elements where it does not.
    """
    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    T = tri.shape[0]
    ints = _grid_objects(pts[:, :2])
    X, Y = ints[0::2], ints[1::2]
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    with np.errstate(all="ignore"):  # floats: the filters (an overflow or a NaN is not `safe`)
        px, py = pts[:, 0], pts[:, 1]
        fx01, fy01 = px[i1] - px[i0], py[i1] - py[i0]
        fx02, fy02 = px[i2] - px[i0], py[i2] - py[i0]
        fx12, fy12 = px[i2] - px[i1], py[i2] - py[i1]
        diffs = np.abs(np.stack([fx01, fy01, fx02, fy02, fx12, fy12]))
        safe = ((diffs == 0) | ((diffs >= _SAFE_LO) & (diffs <= _SAFE_HI))).all(axis=0)
        del diffs
        left, right = fx01 * fy02, fy01 * fx02
        det = left - right
        sure = safe & (np.abs(det) > _CCW_BOUND * (np.abs(left) + np.abs(right)))  # cross != 0 for sure
    # exact integers: the squared edges, once per edge of the mesh (most are on two elements)
    P = pts.shape[0]
    lo = np.concatenate([np.minimum(i1, i2), np.minimum(i0, i2), np.minimum(i0, i1)])  # a, b, c
    hi = np.concatenate([np.maximum(i1, i2), np.maximum(i0, i2), np.maximum(i0, i1)])
    keys, inv = np.unique(lo * np.int64(P) + hi, return_inverse=True)  # P² < 2^63 (P < 3·10⁹)
    ulo, uhi = keys // P, keys % P
    dx, dy = X[uhi] - X[ulo], Y[uhi] - Y[ulo]
    Lu = dx * dx + dy * dy
    del dx, dy
    E = Lu[inv.reshape(3, T)].T.copy()  # (T, 3): a, b, c (opposite vertices 0, 1, 2)
    same = (i0 == i1) | (i1 == i2) | (i0 == i2)
    flat = same.copy()
    q = np.flatnonzero(~sure & ~same)
    if len(q):
        x0, y0 = X[i0[q]], Y[i0[q]]
        cross = (X[i1[q]] - x0) * (Y[i2[q]] - y0) - (Y[i1[q]] - y0) * (X[i2[q]] - x0)
        flat[q[(cross == 0).astype(bool)]] = True
    degenerate = []
    for e in np.flatnonzero(flat).tolist():
        if same[e]:
            v = tri[e]
            p = int(v[0]) if v[0] in (v[1], v[2]) else int(v[1])
            degenerate.append((e, f"two of its vertices are the same point ({_grouped(p)})"))
        else:
            degenerate.append((e, "its vertices are collinear"))
    if degenerate:  # keep the gcd below away from zeros
        E[flat] = 1
    # the order of the three edges (descending): by floats where they are apart beyond rounding
    with np.errstate(all="ignore"):
        L = np.stack([fx12 * fx12 + fy12 * fy12, fx02 * fx02 + fy02 * fy02, fx01 * fx01 + fy01 * fy01], axis=1)
        order = np.argsort(-L, axis=1, kind="stable")
        Ls = np.take_along_axis(L, order, axis=1)
        apart = safe & (Ls[:, 0] - Ls[:, 1] > _LEN_REL * Ls[:, 0]) & (Ls[:, 1] - Ls[:, 2] > _LEN_REL * Ls[:, 1])
    E = np.take_along_axis(E, order, axis=1)
    rest = np.flatnonzero(~apart)
    if len(rest):  # a three-element sorting network on the exact integers
        a, b, c = E[rest, 0], E[rest, 1], E[rest, 2]
        for i, j in ((0, 1), (1, 2), (0, 1)):
            v = [a, b, c]
            lt = (v[i] < v[j]).astype(bool)
            v[i], v[j] = np.where(lt, v[j], v[i]), np.where(lt, v[i], v[j])
            a, b, c = v
        E[rest, 0], E[rest, 1], E[rest, 2] = a, b, c
    triples = []
    for s in range(0, T, _OBJ_CHUNK):  # in blocks: other threads run between them
        a, b, c = E[s:s + _OBJ_CHUNK, 0], E[s:s + _OBJ_CHUNK, 1], E[s:s + _OBJ_CHUNK, 2]
        g = _gcd3(a, b, c)
        triples += zip((a // g).tolist(), (b // g).tolist(), (c // g).tolist())
    for e, _ in degenerate:
        triples[e] = None
    return triples, degenerate


_gcd3 = np.frompyfunc(math.gcd, 3, 1)
#: elements per numpy call on object arrays of Python ints (one call holds the interpreter lock)
_OBJ_CHUNK = 16384


def _bin_index(deg: float, edges: list) -> int:
    """Index of the bin ``[edges[i], edges[i+1])`` holding ``deg`` (the last bin closed)."""
    i = bisect_right(edges, round(deg, 9)) - 1
    return min(max(i, 0), len(edges) - 2)


#: the names :meth:`MeshReport.per_element` knows
PER_ELEMENT = ("K", "alpha_now_deg", "alpha_min_deg", "alpha_limit_deg", "improvement", "ending_case")
#: short names of the ending cases of Theorem 3: ``ENDING_CASES[code - 1]`` for the codes 1, 2, 3
#: of ``per_element("ending_case")`` (and ``Orbit.ending_case``)
ENDING_CASES = ("t(N−1) ⇄ t(N)", "t(N) right, fixed", "t(N) ⇄ t(N+1)")

_RAD2DEG = 180.0 / math.pi  # what math.degrees multiplies by (so is np.degrees)


def _atan2_deg(d: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``degrees(exact._atan2_exact(d_i, x_i))`` for object arrays of Python ints, the same floats.

    ``tan² = d / x²`` is the correctly rounded quotient of the integers (as there); the square root
    is IEEE (correctly rounded in numpy as in ``math``); ``atan`` is ``math.atan``.  Entries where
    ``tan²`` is not a normal float go through :func:`exact._atan2_exact` itself.
    """
    n = len(d)
    if n > _OBJ_CHUNK:  # per entry: in blocks, other threads run between them
        return np.concatenate([_atan2_deg(d[s:s + _OBJ_CHUNK], x[s:s + _OBJ_CHUNK]) for s in range(0, n, _OBJ_CHUNK)])
    out = np.empty(n, dtype=np.float64)
    if n == 0:
        return out
    zero = x == 0
    x2 = x * x
    if zero.any():
        x2 = np.where(zero, 1, x2)
    try:
        tan2 = (d / x2).astype(np.float64)
    except OverflowError:  # integers beyond the float range: one at a time, as exact does
        return np.fromiter((math.degrees(exact._atan2_exact(p, q)) for p, q in zip(d.tolist(), x.tolist())),
                           np.float64, n)
    ok = (tan2 >= exact._NORMAL_MIN) & (tan2 < math.inf) & ~zero
    t = np.fromiter(map(math.atan, np.sqrt(np.where(ok, tan2, 1.0)).tolist()), np.float64, n)
    t[t == 0.0] = exact.TINIEST
    neg = (x < 0).astype(bool)
    t = np.where(neg, math.pi - t, t)
    t[zero] = math.pi / 2
    for i in np.flatnonzero(~ok & ~zero).tolist():
        t[i] = exact._atan2_exact(int(d[i]), int(x[i]))
    np.multiply(t, _RAD2DEG, out=out)
    return out


def _clip(i: np.ndarray, hi: int) -> np.ndarray:
    """``np.clip(i, 0, hi)`` of an int array (``np.clip`` looks up the dtype's limits on each call:
    ~60 µs, most of a small call's time)."""
    out = np.maximum(i, 0)
    return np.minimum(out, hi, out=out)


def _bins_of(deg: np.ndarray, edges) -> np.ndarray:
    """:func:`_bin_index` of every entry (``round(deg, 9)`` as Python rounds it near the edges)."""
    e = np.asarray(edges, dtype=np.float64)
    idx = np.searchsorted(e, np.round(deg, 9), side="right") - 1
    lo, hi = e[_clip(idx, len(e) - 1)], e[_clip(idx + 1, len(e) - 1)]
    near = (np.abs(deg - lo) < 1e-7) | (np.abs(deg - hi) < 1e-7)  # where the two roundings could differ
    el = list(edges)
    for i in np.flatnonzero(near).tolist():
        idx[i] = bisect_right(el, round(float(deg[i]), 9)) - 1
    return _clip(idx, len(e) - 2)


def _largest_bins(d: np.ndarray, x: np.ndarray, edges) -> np.ndarray:
    """The bins (:func:`_bins_of`) of the largest angles ``atan2(√d, x)`` (object arrays of Python
    ints), as the exact floats of :func:`_atan2_deg` would put them, without computing those floats
    where it is not needed: the angle from the correctly rounded floats of ``d`` and ``x`` is within
    ~1e-13° of the true angle (each input off by 2^-53 relative, √ and atan2 a few ulps), and so is
    the exact path's float; wherever that estimate is more than 1e-6° from every bin edge, both
    round to the same bin.  The others (and any value beyond the float range) take the exact path."""
    n = len(d)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    try:
        df, xf = _floats(d), _floats(x)
    except OverflowError:
        return _bins_of(_atan2_deg(d, x), edges)
    with np.errstate(all="ignore"):
        est = np.degrees(np.arctan2(np.sqrt(df), xf))
    e = np.asarray(edges, dtype=np.float64)
    ok = np.isfinite(df) & np.isfinite(xf) & (df >= exact._NORMAL_MIN) & (np.abs(xf) >= exact._NORMAL_MIN)
    j = np.searchsorted(e, est, side="right") - 1
    lo, hi = e[_clip(j, len(e) - 1)], e[_clip(j + 1, len(e) - 1)]
    ok &= (np.abs(est - lo) > 1e-6) & (np.abs(est - hi) > 1e-6)  # (a NaN is not ok)
    idx = _clip(j, len(e) - 2)
    bad = np.flatnonzero(~ok)
    if len(bad):
        idx[bad] = _bins_of(_atan2_deg(d[bad], x[bad]), edges)
    return idx


def _dense_ranks(key: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Rank of each exact integer ``key`` (object array) among those of its segment ``seg``
    (non-decreasing ids): 0 for the smallest, equal keys equal ranks.

    Sorted by the correctly rounded floats (monotone: ``x < y`` implies ``fl(x) <= fl(y)``, so a
    strict float order is the exact order); runs of equal floats are ordered by the integers."""
    n = len(key)
    try:
        kf = _floats(key)
    except OverflowError:
        kf = np.array([float(k) if k.bit_length() < 1020 else math.inf for k in key.tolist()])
    order = np.lexsort((kf, seg))
    ks, ss = kf[order], seg[order]
    same = np.zeros(n, dtype=bool)  # same[i]: sorted i is in the segment of i-1 with the same float
    same[1:] = (ss[1:] == ss[:-1]) & (ks[1:] == ks[:-1])
    new = ~same
    if same.any():  # runs of equal floats: order them by the exact integers
        starts = np.flatnonzero(new[:-1] & same[1:])
        ends = np.searchsorted(np.flatnonzero(new), starts, side="right")
        bounds = np.append(np.flatnonzero(new), n)
        for st, e in zip(starts.tolist(), bounds[ends].tolist()):
            idx = sorted(order[st:e].tolist(), key=lambda i: (key[i], i))
            order[st:e] = idx
            vals = [key[i] for i in idx]
            for q in range(1, len(idx)):
                new[st + q] = vals[q] != vals[q - 1]
    ranks = np.cumsum(new) - 1
    seg_start = np.ones(n, dtype=bool)
    seg_start[1:] = ss[1:] != ss[:-1]
    base = np.maximum.accumulate(np.where(seg_start, ranks, 0))
    out = np.empty(n, dtype=np.int64)
    out[order] = ranks - base
    return out


def _obj(values) -> np.ndarray:
    a = np.empty(len(values), dtype=object)
    for s in range(0, len(values), _OBJ_CHUNK):  # in blocks: other threads run between them
        a[s:s + _OBJ_CHUNK] = values[s:s + _OBJ_CHUNK]
    return a


def _in_blocks(fn, *arrays) -> np.ndarray:
    """``fn(*arrays)`` for an entry-wise ``fn`` on object arrays, in blocks of :data:`_OBJ_CHUNK`
    entries (one numpy call on Python ints holds the interpreter lock: other threads, the window's
    among them, run between blocks); the same array as one call."""
    n = len(arrays[0])
    if n <= _OBJ_CHUNK:
        return fn(*arrays)
    return np.concatenate([fn(*(a[s:s + _OBJ_CHUNK] for a in arrays)) for s in range(0, n, _OBJ_CHUNK)])


def _floats(x: np.ndarray) -> np.ndarray:
    """``x.astype(np.float64)`` (object array of Python ints) in blocks; raises OverflowError as
    that call does."""
    return _in_blocks(lambda v: v.astype(np.float64), x) if len(x) else x.astype(np.float64)


def _heron(a, b, c):
    k = a + b - c
    return 4 * (a * b) - k * k


def _triples_list(A, B, C) -> list:
    """``list(zip(A.tolist(), B.tolist(), C.tolist()))``, in blocks."""
    out: list = []
    for s in range(0, len(A), _OBJ_CHUNK):
        e = s + _OBJ_CHUNK
        out += zip(A[s:e].tolist(), B[s:e].tolist(), C[s:e].tolist())
    return out


#: shapes per block of :meth:`_Tables._derive`
DERIVE_BLOCK = 1 << 15


class _Tables:
    """The orbits of a mesh's distinct shapes as flat arrays (built once per mesh, any level after).

    Per shape ``s``: ``K, cs`` (cycle start), ``N``, ``case``, ``w`` (elements), ``off`` (its first
    class in the flat class arrays), ``jmin, jmax, jcyc`` (exact: smallest smallest angle over the
    orbit, largest, smallest over the cycle).  Per class: ``trip`` (Python tuple), ``shape``, ``j``,
    ``alpha, gamma`` (degrees), ``bs, bg`` (bins), ``cid`` (which count it takes, see
    :meth:`count_values`).  ``rec_*``: the classes where a new smallest smallest angle of the orbit
    first appears (exact), ``rec_off`` per shape.
    """

    def __init__(self, shapes, w, first_element, element_ids, bins, bins_largest, thr):
        S = len(shapes)
        b = _exact_base(shapes, lambda s: element_ids[first_element[s]], bins, bins_largest)
        self.S, self.K, self.cs, self.N, self.case = S, b.K, b.cs, b.N, b.case
        self.w = np.asarray(w, dtype=np.int64)
        self.off = np.zeros(S + 1, dtype=np.int64)
        np.cumsum(b.K, out=self.off[1:])
        self.shape, self.j = b.shape, b.j
        self.trip = b.trip
        self.alpha, self.bs, self.bg = b.alpha, b.bs, b.bg
        self._derive(b.r, self.alpha < thr, bins, bins_largest)
        self.A_sum = np.bincount(self.cid, self._wc * self.alpha, self.n_ids)  # for the mean (float)

    def _derive(self, r, below, bins, bins_largest):
        """Everything else from the orbits' structure (``K, cs, off, shape, j, w``), the exact rank
        ``r`` of each class's key within its orbit, its bins ``bs, bg`` and ``below`` (its smallest
        angle below the threshold).  Per block of :data:`DERIVE_BLOCK` shapes (their classes one
        contiguous slice: every value but the sums is the shape's own, and the sums are of element
        counts, exact in any order): the arrays of a block stay in the cache."""
        S, K, cs, off = self.S, self.K, self.cs, self.off
        Ct = int(off[-1])
        self.below = below
        # count ids: class j < cs takes 2^m C(m, j) (id j); a cycle class takes the cycle's
        # share, which depends on (cs, cycle length, position): ids P + 2g + position
        P = int(cs.max()) + 1 if S else 1
        L = K - cs
        g_key = cs * 2 + (L - 1)
        present = np.bincount(g_key) > 0 if S else np.zeros(0, dtype=bool)  # np.unique, without a sort
        groups = np.flatnonzero(present)
        g_of = (np.cumsum(present) - 1)[g_key]
        self.P = P
        self.groups = [(int(gk) // 2, int(gk) % 2 + 1) for gk in groups]  # (cs, L)
        self.n_ids = n_ids = P + 2 * len(groups)
        # (a cycle class's id, P + 2g + (j - cs), is its shape's P + 2g - cs plus its j)
        cid_of = P + 2 * g_of.reshape(-1) - cs
        two_cycle = L == 2
        kw = int(K.max()) + 1 if S else 1
        nb, ng = len(bins) - 1, len(bins_largest) - 1
        self.jmin, self.jmax, self.jcyc = (np.empty(S, dtype=np.int64) for _ in range(3))
        self.degrades, self.improves = np.empty(S, dtype=bool), np.empty(S, dtype=bool)
        rec_counts = np.empty(S, dtype=np.int64)
        self.cycle = np.empty(Ct, dtype=bool)
        self.cid = np.empty(Ct, dtype=np.int64)
        self.L_c = np.empty(Ct, dtype=np.int64)
        self._wi = np.empty(Ct, dtype=np.int64)  # (the weights per class: element counts)
        self._wc = np.empty(Ct, dtype=np.float64)  # exact: weights are element counts < 2^53
        W_s, W_g, W_below = np.zeros(n_ids * nb), np.zeros(n_ids * ng), np.zeros(n_ids)
        rec_cls, rec_j = [], []
        for s0 in range(0, S, DERIVE_BLOCK):
            s1 = min(S, s0 + DERIVE_BLOCK)
            c0, c1 = int(off[s0]), int(off[s1])
            sh, j, rb = self.shape[c0:c1], self.j[c0:c1], r[c0:c1]
            o = off[s0:s1] - c0  # the block's orbits' first classes, in the block
            # exact extremes of each orbit from the exact rank of every class's key within its orbit
            big = sh - s0
            big *= kw  # one increasing run per orbit: a segmented max
            big += rb
            run = np.maximum.accumulate(big)
            rec = np.ones(c1 - c0, dtype=bool)
            np.greater(big[1:], run[:-1], out=rec[1:])  # a new strict maximum of the key: a new smallest angle
            del big, run
            rec[o] = True
            rc = np.flatnonzero(rec)
            rj = j[rc]
            rec_cls.append(rc + c0)
            rec_j.append(rj)
            counts = np.bincount(sh[rc] - s0, minlength=s1 - s0)
            rec_counts[s0:s1] = counts
            self.jmin[s0:s1] = rj[np.cumsum(counts) - 1]  # the last record: the first class of largest key
            zero = np.flatnonzero(rb == 0)  # rank 0: the smallest key, the largest smallest angle
            sz = sh[zero]  # non-decreasing: every orbit has one; the first of each
            first = np.flatnonzero(np.concatenate([[True], sz[1:] != sz[:-1]])) if len(sz) else sz
            self.jmax[s0:s1] = zero[first] - o
            csb = cs[s0:s1]
            nxt = np.minimum(o + csb + 1, c1 - c0 - 1)  # (read only where a 2-cycle: within its orbit)
            jcyc = np.where(two_cycle[s0:s1] & (rb[nxt] > rb[o + csb]), csb + 1, csb)
            self.jcyc[s0:s1] = jcyc
            self.degrades[s0:s1] = self.jmin[s0:s1] > 0
            self.improves[s0:s1] = rb[o + jcyc] < rb[o]
            cycle = self.cycle[c0:c1]
            np.greater_equal(j, cs[sh], out=cycle)
            cid = self.cid[c0:c1]
            np.take(cid_of, sh, out=cid)
            cid += j
            np.copyto(cid, j, where=~cycle)
            np.take(L, sh, out=self.L_c[c0:c1])
            wi = self._wi[c0:c1]
            np.take(self.w, sh, out=wi)
            wc = self._wc[c0:c1]
            wc[:] = wi
            flat = np.multiply(cid, nb)
            flat += self.bs[c0:c1]
            W_s += np.bincount(flat, wc, n_ids * nb)
            np.multiply(cid, ng, out=flat)
            flat += self.bg[c0:c1]
            W_g += np.bincount(flat, wc, n_ids * ng)
            del flat
            W_below += np.bincount(cid, wc * below[c0:c1], n_ids)
        self.rec_cls = np.concatenate(rec_cls) if rec_cls else np.zeros(0, dtype=np.int64)
        self.rec_j = np.concatenate(rec_j) if rec_j else np.zeros(0, dtype=np.int64)
        self.rec_off = np.zeros(S + 1, dtype=np.int64)
        np.cumsum(rec_counts, out=self.rec_off[1:])
        self.W_s = W_s.reshape(n_ids, nb)
        self.W_g = W_g.reshape(n_ids, ng)
        self.W_below = W_below

    def argmin_alpha(self, idx: np.ndarray) -> tuple[int, float]:
        """``(k, alpha[idx[k]])`` with ``k`` the first position of the smallest exact angle."""
        a = self.alpha[idx]
        k = int(np.argmin(a))
        return k, float(a[k])

    @cached_property
    def uid(self) -> np.ndarray:
        """Per class, a number of its triple (equal triples, equal numbers: 0, 1, … in the order
        first seen), by one hash of each triple."""
        index = dict.fromkeys(self.trip)
        index = dict(zip(index, range(len(index))))
        return np.fromiter(map(index.__getitem__, self.trip), np.int64, len(self.trip))

    def count_values(self, m: int) -> list:
        """Exact count of one class with count id ``i`` at level ``m``, per id (SPEC §3 closed form,
        the one of :func:`counts.counts_at`): ``2^m C(m, j)`` before the cycle; a fixed right class
        holds the rest ``4^m − Σ_{j<cs} 2^m C(m, j)``, a 2-cycle's second class ``2·rest_{m-1}`` and
        its first the remainder."""
        P = self.P
        pre = [b << m for b in _binomials(m, P)]
        pref = [0]
        for v in pre:
            pref.append(pref[-1] + v)
        if m:
            b1 = _binomials(m - 1, P)
            pref1 = [0]
            for v in b1:
                pref1.append(pref1[-1] + v)
        out = pre + [0] * (2 * len(self.groups))
        full = 1 << (2 * m)
        for g, (c0, L) in enumerate(self.groups):
            rest = full - pref[c0]
            if L == 1:
                out[P + 2 * g] = rest
            else:
                last = 2 * ((1 << (2 * (m - 1))) - (pref1[c0] << (m - 1))) if m else 0
                out[P + 2 * g], out[P + 2 * g + 1] = rest - last, last
        return out


class _Base:
    """The exact orbits of some shapes (:func:`_exact_base`)."""


def _exact_base(shapes, element_of, bins, bins_largest) -> _Base:
    """The orbits of ``shapes`` (reduced triples) on exact integers: per shape ``K, cs, N, case``;
    per class (ordered by shape, class) ``shape, j, trip, alpha, bs, bg`` and ``r`` (the exact rank
    of its key within its orbit).  ``element_of(s)`` names an element for a message.  A few shapes
    (:data:`FEW_SHAPES`) one at a time on Python integers (:func:`_exact_base_few`: the same values)."""
    if len(shapes) <= FEW_SHAPES:
        few = _exact_base_few(shapes, element_of, bins, bins_largest)
        if few is not None:
            return few
    A0 = _obj([t[0] for t in shapes])
    B0 = _obj([t[1] for t in shapes])
    C0 = _obj([t[2] for t in shapes])
    # every object-integer step in blocks (_in_blocks): a worker thread lets the window run
    d = _in_blocks(_heron, A0, B0, C0)  # 16·Area² = 2(ab+bc+ca) − (a²+b²+c²) (Heron), one per orbit
    bad = _in_blocks(lambda dd, c: ((dd <= 0) | (c <= 0)).astype(bool), d, C0)
    for s in np.flatnonzero(bad).tolist():  # compute_orbit says why, as the reference did
        _orbit_or_mesh_error(shapes[s], element_of(s))
    out = _Base()
    out.K, out.cs, out.N, out.case, (A, B, C), out.shape, out.j = _orbits(shapes, A0, B0, C0, element_of)
    out.A, out.B, out.C = A, B, C
    out.trip = _triples_list(A, B, C)
    dc = _in_blocks(d.__getitem__, out.shape)
    key = _in_blocks(lambda a, b, c: a + b - c, A, B, C)  # the larger, the smaller the smallest angle (same area in an orbit)
    out.alpha = _atan2_deg(dc, key)
    out.bs = _bins_of(out.alpha, bins)
    out.bg = _largest_bins(dc, _in_blocks(lambda a, b, c: b + c - a, A, B, C), bins_largest)
    out.r = _dense_ranks(key, out.shape)
    return out


#: up to this many shapes, :func:`_exact_base` steps them one at a time on Python integers (its ~100
#: numpy calls on small object arrays cost ~0.9 ms whatever their size: a small mesh's few exact shapes)
FEW_SHAPES = 64
#: the longest obtuse run :func:`_exact_base_few` steps (longer: the arrays' path, its caps and messages)
_FEW_RUN = 500


def _exact_base_few(shapes, element_of, bins, bins_largest):
    """:func:`_exact_base` of a few shapes, each stepped on Python integers as :func:`_orbits` steps
    the arrays (Theorem 3's endings recognised the same way), the angles by
    :func:`exact._atan2_exact` (the floats :func:`_atan2_deg` gives, entry by entry), the bins of both
    by one :func:`_bins_of` each (:func:`_largest_bins` gives the bins of these exact floats), the
    ranks of the keys within each orbit.  None (the arrays' path then) where an entry is not a Python
    int, a shape is degenerate without :func:`orbit.compute_orbit` saying so, or an obtuse run is
    longer than :data:`_FEW_RUN` (below every orbit cap: the arrays' path would give the same orbit)."""
    bad = []
    for s, t in enumerate(shapes):
        a, b, c = t
        if type(a) is not int or type(b) is not int or type(c) is not int:
            return None
        k = a + b - c
        if 4 * (a * b) - k * k <= 0 or c <= 0:
            bad.append(s)
    for s in bad:  # compute_orbit says why, as the arrays' path does
        _orbit_or_mesh_error(shapes[s], element_of(s))
    if bad:
        return None
    S = len(shapes)
    K, cs, N, case = [0] * S, [0] * S, [0] * S, [0] * S
    trip, shape, jj, alpha, gamma, r = [], [], [], [], [], []
    atan2 = exact._atan2_exact
    for s, t in enumerate(shapes):
        a, b, c = t
        k = a + b - c
        d0 = 4 * (a * b) - k * k  # 16·Area², one per orbit
        seq = [t]
        prev = None
        j = 0
        while a > b + c:  # obtuse: the next class
            if j >= _FEW_RUN:
                return None
            prev, t = t, f(t)
            a, b, c = t
            seq.append(t)
            j += 1
        u = f(t)
        if u == t:
            K[s], cs[s], case[s] = j + 1, j, 2
        elif j and u == prev:
            K[s], cs[s], case[s] = j + 1, j - 1, 1
        else:
            if f(u) != t:  # pragma: no cover - contradicts Theorem 3; compute_orbit raises it
                _orbit_or_mesh_error(shapes[s], element_of(s))
                raise AssertionError("an orbit that ends in none of Theorem 3's ways")
            K[s], cs[s], case[s] = j + 2, j, 3
            seq.append(u)
        N[s] = j
        keys = [p + q - w for p, q, w in seq]
        rank = {v: i for i, v in enumerate(sorted(set(keys)))}
        for i, (cl, key) in enumerate(zip(seq, keys)):
            p, q, w = cl
            trip.append(cl)
            shape.append(s)
            jj.append(i)
            alpha.append(atan2(d0, key))
            gamma.append(atan2(d0, q + w - p))
            r.append(rank[key])
    out = _Base()
    out.K, out.cs, out.N, out.case = (np.array(v, dtype=np.int64) for v in (K, cs, N, case))
    out.shape, out.j, out.r = (np.array(v, dtype=np.int64) for v in (shape, jj, r))
    out.A, out.B, out.C = (_obj([x[i] for x in trip]) for i in range(3))
    out.trip = trip
    out.alpha = np.array(alpha, dtype=np.float64)
    out.alpha *= _RAD2DEG  # (as _atan2_deg multiplies)
    g = np.array(gamma, dtype=np.float64)
    g *= _RAD2DEG
    out.bs = _bins_of(out.alpha, bins)
    out.bg = _bins_of(g, bins_largest)
    return out


def _distinct(ids: np.ndarray) -> int:
    """How many different numbers ``ids`` holds."""
    if not len(ids):
        return 0
    seen = np.zeros(int(ids.max()) + 1, dtype=bool)
    seen[ids] = True
    return int(np.count_nonzero(seen))


def _binomials(n: int, count: int) -> list[int]:
    from .counts import _binomials as b

    return b(n, count)


def _orbit_or_mesh_error(t, element_id):
    try:
        return compute_orbit(t)
    except FourtleError as err:
        raise MeshError(f"Element {_grouped(int(element_id))}: {err}") from None


def _orbits(shapes, A0, B0, C0, element_of):
    """The orbits of all shapes at once, as flat object arrays ordered by (shape, class).

    All shapes step together while obtuse (the longest squared edge then strictly decreases, so
    obtuse classes never repeat); at its first non-obtuse class ``t_N`` each orbit ends in one of
    Theorem 3's three ways, recognised exactly: ``f(t_N) = t_N`` (case 2), ``f(t_N) = t_{N-1}``
    (case 1), or a new ``t_{N+1}`` with ``f(t_{N+1}) = t_N`` (case 3).  The last few long orbits
    finish one at a time in :func:`orbit.compute_orbit` (:func:`_long_orbit`): the one scalar loop.
    Returns ``K, cs, N, case, (A, B, C), shape, j``.
    """
    S = len(shapes)
    K = np.zeros(S, dtype=np.int64)
    cs = np.zeros(S, dtype=np.int64)
    N = np.zeros(S, dtype=np.int64)
    case = np.zeros(S, dtype=np.int64)
    parts = [(A0, B0, C0, np.arange(S, dtype=np.int64), 0)]
    alone: list = []  # shapes finished one at a time
    idx = np.arange(S, dtype=np.int64)
    a, b, c = A0, B0, C0
    pa = pb = pc = None  # t_{j-1} of the active shapes
    j = 0
    while len(idx):
        ob = (a > b + c).astype(bool)
        fin = ~ob
        if fin.any():
            fa, fb, fc, fi = a[fin], b[fin], c[fin], idx[fin]
            ua, ub, uc = f_arrays(fa, fb, fc)
            fixed = ((ua == fa) & (ub == fb) & (uc == fc)).astype(bool)
            back = np.zeros(len(fi), dtype=bool)
            if j:
                back = ((ua == pa[fin]) & (ub == pb[fin]) & (uc == pc[fin])).astype(bool) & ~fixed
            va, vb, vc = f_arrays(ua, ub, uc)
            three = ((va == fa) & (vb == fb) & (vc == fc)).astype(bool) & ~fixed & ~back
            odd = ~(fixed | back | three)
            if odd.any():  # pragma: no cover - contradicts Theorem 3; compute_orbit raises it
                for s in fi[odd].tolist():
                    _orbit_or_mesh_error(shapes[s], element_of(s))
                raise AssertionError("an orbit that ends in none of Theorem 3's ways")
            N[fi] = j
            K[fi] = j + 1 + three
            cs[fi] = np.where(back, j - 1, j)
            case[fi] = np.where(fixed, 2, np.where(back, 1, 3))
            if three.any():
                parts.append((ua[three], ub[three], uc[three], fi[three], j + 1))
        if not ob.any():
            break
        idx, a, b, c = idx[ob], a[ob], b[ob], c[ob]
        if len(idx) <= 16 and j >= 64:  # a few long orbits: one at a time
            alone = idx.tolist()
            break
        pa, pb, pc = a, b, c
        a, b, c = f_arrays(a, b, c)
        j += 1
        parts.append((a, b, c, idx, j))
    A = np.concatenate([p[0] for p in parts])
    B = np.concatenate([p[1] for p in parts])
    C = np.concatenate([p[2] for p in parts])
    sh = np.concatenate([p[3] for p in parts])
    jj = np.concatenate([np.full(len(p[3]), p[4], dtype=np.int64) for p in parts])
    if alone:
        keep = ~np.isin(sh, alone)
        A, B, C, sh, jj = A[keep], B[keep], C[keep], sh[keep], jj[keep]
        more = [(s, _long_orbit(shapes[s], element_of(s))) for s in alone]
        for s, (seq, start, n, c_) in more:
            K[s], cs[s], N[s], case[s] = len(seq), start, n, c_
        A = np.concatenate([A] + [_obj([t[0] for t in m[1][0]]) for m in more])
        B = np.concatenate([B] + [_obj([t[1] for t in m[1][0]]) for m in more])
        C = np.concatenate([C] + [_obj([t[2] for t in m[1][0]]) for m in more])
        sh = np.concatenate([sh] + [np.full(len(m[1][0]), m[0], dtype=np.int64) for m in more])
        jj = np.concatenate([jj] + [np.arange(len(m[1][0]), dtype=np.int64) for m in more])
    order = np.lexsort((jj, sh))
    return K, cs, N, case, (A[order], B[order], C[order]), sh[order], jj[order]


def _long_orbit(t, element_id):
    """``(classes, cycle_start, N, case)`` of ``t`` by :func:`orbit.compute_orbit` (its caps,
    messages and checks), a failure said with the element's id."""
    o = _orbit_or_mesh_error(t, element_id)
    return tuple(o.triples), o.cycle_start, o.first_nonobtuse, o.ending_case


class _LazyList(Sequence):
    """A read-only list whose items are made when read (orbits, shape infos of 64 000 shapes)."""

    def __init__(self, n, make, made=None):
        self._n, self._make, self._made = n, make, ({} if made is None else made)

    def __len__(self):
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._n))]
        i = operator.index(i)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError("index out of range")
        v = self._made.get(i)
        if v is None:
            v = self._made[i] = self._make(i)
        return v


@dataclass
class LevelStats:
    """The level-``m`` part of a mesh report (:meth:`MeshReport.stats_at`): exact integers, angles
    shown as floats.  ``class_counts`` (orbit triple -> exact count) is made when first read."""

    level: int
    triangles: int
    threshold_deg: float
    smallest_angle_deg: dict  # level_0, level_m, limit
    worst_where: dict  # the same keys -> {"element", "class"}
    histogram: dict  # edges_deg, level_0, level_m, limit_fraction, limit_fraction_exact
    histogram_largest: dict  # edges_deg, level_0, level_m
    fraction_below: dict  # level_0, level_m, limit (Fractions)
    mean_smallest_deg: float
    _tables: object = field(repr=False, compare=False, default=None)
    _cv: list = field(repr=False, compare=False, default=None)

    @property
    def classes_at_level(self) -> int:
        """How many distinct classes the mesh holds at this level."""
        if "class_counts" in self.__dict__:
            return len(self.class_counts)
        t = self._tables
        if self.level == 0:  # (every element is its class 0: the distinct shapes, distinct triples)
            return int(t.S)
        held = np.array([c != 0 for c in self._cv], dtype=bool)[t.cid]
        return _distinct(t.uid[held])

    @cached_property
    def class_counts(self) -> dict:
        t, cv = self._tables, self._cv
        w = t.w.tolist()
        out: dict = {}
        get = out.get
        for u, s, i in zip(t.trip, t.shape.tolist(), t.cid.tolist()):
            c = cv[i]
            if c:
                c *= w[s]
                out[u] = get(u, 0) + c
        return out


class _LazyMean:
    """The mean smallest angle of a level (:attr:`LevelStats.mean_smallest_deg`), computed when
    first read: it needs the exact angle of every class, which the report itself does not."""

    def __init__(self, t, cv, full, nz, n):
        self.args = (t, cv, full, nz, n)

    def value(self) -> float:
        t, cv, full, nz, n = self.args
        return float(sum((cv[i] / full) * float(t.A_sum[i]) for i in nz.tolist())) / n


def _get_mean(self) -> float:
    v = self.__dict__["_mean"]
    if isinstance(v, _LazyMean):
        v = self.__dict__["_mean"] = v.value()
    return v


def _set_mean(self, v) -> None:
    self.__dict__["_mean"] = v


LevelStats.mean_smallest_deg = property(_get_mean, _set_mean, doc="The mean smallest angle (degrees) "
                                        "over all triangles of the level (float).")


class MeshReport:
    """Everything the report of a mesh says; ``to_json()`` is the CLI's ``--json``.

    Built once per mesh (the orbits of its distinct shapes as flat arrays); ``stats_at(m)`` gives
    any level without recomputing an orbit, ``per_element(name)`` one value per element and
    ``level_series(levels)`` the worst and mean smallest angle per level.  The attributes of level
    :attr:`level` (``histogram``, ``class_counts`` …) are those of ``stats_at(level)``.
    """

    def __init__(self, mesh, tables: _Tables, shapes, element_shape, first_element, level, thr, bins, bins_largest):
        self._t = t = tables
        try:  # (which mesh this is the report of: :meth:`describes`)
            self._mesh = weakref.ref(mesh)
        except TypeError:
            self._mesh = None
        self.path = getattr(mesh, "path", None)
        self.element_ids = np.asarray(mesh.element_ids)
        self.n_elements = int(len(element_shape))
        self.skipped = list(getattr(mesh, "skipped", []))
        self.notes = list(getattr(mesh, "notes", []))
        self.threshold_deg = thr
        self._shapes = shapes  # a list, or a function making it (the fast report: when first read)
        self.element_shape = element_shape
        self._first = first_element  # (S,) the first element holding each shape
        self._bins, self._bins_largest = list(bins), list(bins_largest)
        self._made_orbits, self._made_info = {}, {}  # (the lists' items, kept here: see ``orbits``)
        self.distinct_shapes_ever = int(t.uid.max()) + 1 if len(t.uid) else 0
        self._fixed()
        self.level = level
        self._stats = self.stats_at(level)

    def describes(self, mesh) -> bool:
        """Whether this is the report of ``mesh`` (that very object, still alive)."""
        return self._mesh is not None and self._mesh() is mesh

    @property
    def orbits(self) -> Sequence:
        """Each shape's :class:`Orbit`, made when first read."""
        # (a new list on each read, on the items kept by the report: a report holding a list of its
        # own bound method would be a reference cycle, and every array of the report would then
        # wait for the garbage collector instead of being freed with the report)
        return _LazyList(self._t.S, self._make_orbit, self._made_orbits)

    @property
    def shape_info(self) -> Sequence:
        """Each shape's orbit summary (a dict), made when first read."""
        return _LazyList(self._t.S, self._make_info, self._made_info)

    @cached_property
    def multiplicity(self) -> list:
        """The elements of each shape (a list of ints, made when first read: the JSON does not need it)."""
        return self._t.w.tolist()

    @property
    def shapes(self) -> list:
        """The distinct shapes' reduced triples, numbered as first seen (made when first read by
        the fast report: its JSON does not need them)."""
        if not isinstance(self._shapes, list):
            self._shapes = self._shapes()
        return self._shapes

    @shapes.setter
    def shapes(self, v) -> None:
        self._shapes = v

    # ------------------------------------------------------------- level-independent parts
    def _fixed(self):
        t, n = self._t, self.n_elements
        o = t.off[:-1]
        nb, ng = len(self._bins) - 1, len(self._bins_largest) - 1
        wf = t.w.astype(np.float64)
        self._h0 = np.bincount(t.bs[o], wf, nb).astype(np.int64).tolist()
        self._g0 = np.bincount(t.bg[o], wf, ng).astype(np.int64).tolist()
        self._below0 = Fraction(int(t.w[t.below[o]].sum()), n)
        # Corollary 11: the cycle holds everything in the limit, half each in a 2-cycle (over 2n)
        share = np.where(t.L_c == 1, 2, 1)
        share *= t._wi
        share *= t.cycle
        self._share = share
        hl = np.bincount(t.bs, share.astype(np.float64), nb).astype(np.int64).tolist()
        self._hl = [Fraction(v, 2 * n) for v in hl]
        self._belowl = Fraction(int(share[t.below].sum()), 2 * n)
        s0, a0 = t.argmin_alpha(o)
        sl, al = t.argmin_alpha(o + t.jmin)
        self._worst0 = (a0, s0, 0)
        self._worstl = (al, sl, int(t.jmin[sl]))

    @cached_property
    def limit_shares(self) -> dict:
        """Orbit triple -> its share of the mesh in the limit, over ``2·n_elements`` (exact)."""
        out: dict = {}
        get = out.get
        for u, v in zip(self._t.trip, self._share.tolist()):
            if v:
                out[u] = get(u, 0) + v
        return out

    def _limit_classes(self) -> int:
        """How many distinct classes hold the mesh in the limit (those of the final cycles)."""
        if "limit_shares" in self.__dict__:
            return len(self.limit_shares)
        return _distinct(self._t.uid[self._share != 0])

    @property
    def limit_fractions(self) -> dict:
        """Corollary 11 for the whole mesh: triple -> exact fraction of its triangles in the limit."""
        d = 2 * self.n_elements
        return {u: Fraction(v, d) for u, v in self.limit_shares.items()}

    def _where(self, s: int, j: int) -> dict:
        return {"element": int(self.element_ids[self._first[s]]), "class": int(j)}

    # ------------------------------------------------------------------ any level
    def _active_records(self, m: int) -> np.ndarray:
        """Per shape, the class (flat index) with the smallest smallest angle among ``t_0 … t_m``."""
        t = self._t
        if t.S and m == 0:  # (each orbit's first record is its class 0, the others come after it)
            return t.rec_cls[t.rec_off[:-1]]
        if t.S and m >= int(t.rec_j.max()):  # every record present: each orbit's last
            return t.rec_cls[t.rec_off[1:] - 1]
        idx = np.where(t.rec_j <= m, np.arange(len(t.rec_j)), -1)
        return t.rec_cls[np.maximum.reduceat(idx, t.rec_off[:-1])] if t.S else idx

    def _worst_at(self, m: int) -> tuple:
        """``(angle, shape, class)`` of the smallest angle at level ``m``: at level 0 each orbit's
        record is its class 0, from the last record's level on its last record (``o + jmin``):
        there the worst of level 0 or of the limit, found once (:meth:`_fixed`)."""
        t = self._t
        if m == 0:
            return self._worst0
        if t.S and m >= int(t.rec_j.max()):
            return self._worstl
        act = self._active_records(m)
        sm, am = t.argmin_alpha(act)
        return am, sm, int(t.j[act[sm]])

    def stats_at(self, m: int) -> LevelStats:
        """The level-``m`` statistics, exact, from the orbits already computed (any ``m`` up to
        :data:`MAX_MESH_LEVEL`)."""
        m = check_level(m, "The level", MAX_MESH_LEVEL)
        t, n = self._t, self.n_elements
        cv = t.count_values(m)
        cvo = _obj(cv)
        nz = np.flatnonzero(t.W_s.any(axis=1))
        hm = [int(x) for x in t.W_s[nz].astype(np.int64).astype(object).T.dot(cvo[nz])] if len(nz) else \
            [0] * (len(self._bins) - 1)
        gm = [int(x) for x in t.W_g[nz].astype(np.int64).astype(object).T.dot(cvo[nz])] if len(nz) else \
            [0] * (len(self._bins_largest) - 1)
        wb = t.W_below.astype(np.int64)
        belowm = sum(cv[i] * int(wb[i]) for i in np.flatnonzero(wb).tolist())
        total = n << (2 * m)
        full = 1 << (2 * m)
        mean = _LazyMean(t, cv, full, nz, n)  # the exact angles of every class: made when read
        worst = {"level_0": self._worst0, "level_m": self._worst_at(m), "limit": self._worstl}
        hl = self._hl
        hist = {"edges_deg": list(self._bins), "level_0": list(self._h0), "level_m": hm,
                "limit_fraction": [float(x) for x in hl],
                "limit_fraction_exact": [f"{x.numerator}/{x.denominator}" for x in hl]}
        hist_l = {"edges_deg": list(self._bins_largest), "level_0": list(self._g0), "level_m": gm}
        return LevelStats(
            level=m, triangles=total, threshold_deg=self.threshold_deg,
            smallest_angle_deg={k: v[0] for k, v in worst.items()},
            worst_where={k: self._where(v[1], v[2]) for k, v in worst.items()},
            histogram=hist, histogram_largest=hist_l,
            fraction_below={"level_0": self._below0, "level_m": Fraction(belowm, total), "limit": self._belowl},
            mean_smallest_deg=mean, _tables=t, _cv=cv)

    def level_series(self, levels) -> dict:
        """``{"levels", "worst", "mean", "worst_where"}``: per level, the worst smallest angle
        (degrees; the exact smallest of each orbit's classes present, shown as a float) and the
        mean smallest angle over all triangles of that level (float)."""
        levels = [check_level(m, "The level", MAX_MESH_LEVEL) for m in levels]
        t, n = self._t, self.n_elements
        worst, mean, where = [], [], []
        A = t.A_sum
        ids = np.flatnonzero(A).tolist()
        for m in levels:
            am, s, j = self._worst_at(m)
            worst.append(am)
            where.append(self._where(s, j))
            cv, full = t.count_values(m), 1 << (2 * m)
            mean.append(float(sum((cv[i] / full) * float(A[i]) for i in ids)) / n)
        return {"levels": levels, "worst": worst, "mean": mean, "worst_where": where}

    def per_element(self, name: str) -> np.ndarray:
        """One value per element (in the order of :attr:`element_shape`): ``K``,
        ``alpha_now_deg``, ``alpha_min_deg`` (the smallest angle any descendant will ever have),
        ``alpha_limit_deg`` (the smallest angle among the classes of the orbit's final cycle, which
        hold all triangles in the limit), ``improvement`` (``alpha_limit / alpha_now``) or
        ``ending_case`` (1, 2, 3; named by ``ENDING_CASES[code - 1]``)."""
        t = self._t
        o = t.off[:-1]
        if name == "K":
            per = t.K
        elif name == "alpha_now_deg":
            per = t.alpha[o]
        elif name == "alpha_min_deg":
            per = t.alpha[o + t.jmin]
        elif name == "alpha_limit_deg":
            per = t.alpha[o + t.jcyc]
        elif name == "improvement":
            per = t.alpha[o + t.jcyc] / t.alpha[o]
        elif name == "ending_case":
            per = t.case
        else:
            raise FourtleError(f"There is no per-element value {name!r}: {', '.join(PER_ELEMENT)}.")
        return per[self.element_shape]

    def smallest_at_level(self, m: int | None) -> np.ndarray:
        """Per element (the order of :attr:`element_shape`), the smallest angle (degrees) of its
        descendants at level ``m``: the worst of the classes ``t_0 … t_min(m, K-1)`` of its orbit,
        the ones present at that level (SPEC §7), chosen exactly; ``m = None`` is the limit (every
        class of the orbit: ``alpha_min_deg``).  From the orbits, without refining: vectorized
        over the distinct shapes."""
        t = self._t
        if m is None:
            per = t.alpha[t.off[:-1] + t.jmin]
        else:
            per = t.alpha[self._active_records(check_level(m, "The level", MAX_MESH_LEVEL))]
        return per[self.element_shape]

    def class_smallest_deg(self, element: np.ndarray, cls: np.ndarray) -> np.ndarray:
        """The smallest angle (degrees) of class ``cls[i]`` of the orbit of element ``element[i]``
        (positions in :attr:`element_shape`): a refined face's own smallest angle, from the exact
        class triple (:attr:`RefinedTriMesh.element` and ``cls`` of a uniform refinement)."""
        t = self._t
        e = np.asarray(element, dtype=np.int64)
        j = np.asarray(cls, dtype=np.int64)
        s = self.element_shape[e]
        if len(j) and (j.min() < 0 or (j >= t.K[s]).any()):
            raise FourtleError("A class index is outside its element's orbit.")
        return t.alpha[t.off[s] + j]

    # ---------------------------------------------------------------- SPEC §4 claims
    def claims_of(self, element: int) -> dict:
        """The published claims of SPEC §4 (:func:`bounds.evaluate`, key -> ``Bound``) for the element
        at position ``element`` (the order of :attr:`element_shape` and :meth:`per_element`)."""
        e = operator.index(element)
        if not 0 <= e < self.n_elements:
            raise FourtleError(f"There is no element {e}: the mesh has {_grouped(self.n_elements)} elements.")
        return self._claims(int(self.element_shape[e]))

    def _claims(self, s: int) -> dict:
        from .bounds import evaluate

        cache = self.__dict__.setdefault("_claims_cache", {})
        v = cache.get(s)
        if v is None:
            v = cache[s] = evaluate(self.orbits[s])
        return v

    def claims_summary(self, progress=None) -> dict:
        """Per claim of SPEC §4, over the elements: how many it holds for, fails for, and whose
        triangle does not meet its hypothesis, and the first failing elements (numbers in the file).

        Evaluates every distinct shape once (about 0.3 ms each: seconds for a mesh of tens of
        thousands of shapes; run it in a worker).  ``progress(fraction)`` is called now and then."""
        out: dict = {}
        w = self._t.w.tolist()
        failing: dict = {}
        for s in range(self._t.S):
            if progress is not None and s % 1024 == 0:
                progress(s / max(1, self._t.S))
            for key, b in self._claims(s).items():
                d = out.setdefault(key, {"holds": 0, "fails": 0, "hypothesis_not_met": 0})
                if not b.hypothesis_met:
                    d["hypothesis_not_met"] += w[s]
                elif b.holds:
                    d["holds"] += w[s]
                else:
                    d["fails"] += w[s]
                    failing.setdefault(key, []).append(s)
        bad_shapes = {k: set(v) for k, v in failing.items()}
        for key, d in out.items():
            shapes = bad_shapes.get(key, set())
            d["failing_elements"] = [int(self.element_ids[e]) for e in np.flatnonzero(
                np.isin(self.element_shape, list(shapes)))[:20]] if shapes else []
        return out

    # ---------------------------------------------------------------- per-shape objects
    def _make_orbit(self, s: int) -> Orbit:
        t = self._t
        a, b = int(t.off[s]), int(t.off[s + 1])
        seq = t.trip[a:b]
        classes = ClassSequence(seq)
        orbit = Orbit(classes, int(t.cs[s]), int(t.N[s]), int(t.case[s]))
        orbit.cache["triples"] = classes._triples
        return orbit

    def _make_info(self, s: int) -> dict:
        t = self._t
        o = int(t.off[s])
        jmin, jmax, jcyc = int(t.jmin[s]), int(t.jmax[s]), int(t.jcyc[s])
        return {
            "K": int(t.K[s]), "cycle_start": int(t.cs[s]), "ending_case": int(t.case[s]),
            "first_nonobtuse": int(t.N[s]),
            "alpha_now_deg": float(t.alpha[o]), "alpha_min_deg": float(t.alpha[o + jmin]),
            "alpha_max_deg": float(t.alpha[o + jmax]), "alpha_limit_bulk_deg": float(t.alpha[o + jcyc]),
            "alpha_min_class": jmin, "alpha_max_class": jmax,
            "degrades": bool(t.degrades[s]), "improves": bool(t.improves[s]),
        }

    # ---------------------------------------------------------------- level m (the report's)
    @property
    def smallest_angle_deg(self) -> dict:
        return self._stats.smallest_angle_deg

    @property
    def worst_where(self) -> dict:
        return self._stats.worst_where

    @property
    def histogram(self) -> dict:
        return self._stats.histogram

    @property
    def histogram_largest(self) -> dict:
        return self._stats.histogram_largest

    @property
    def fraction_below(self) -> dict:
        return self._stats.fraction_below

    @property
    def class_counts(self) -> dict:
        return self._stats.class_counts

    @property
    def K_max(self) -> int:
        return int(self._t.K.max())

    @property
    def K_distribution(self) -> dict:
        tot = np.bincount(self._t.K, self._t.w.astype(np.float64))
        return {int(k): int(tot[k]) for k in np.flatnonzero(np.bincount(self._t.K))}

    @property
    def degrading_elements(self) -> list[int]:
        return self._degrading().tolist()

    def _degrading(self) -> np.ndarray:
        bad = self._t.degrades[self.element_shape]
        return np.asarray(self.element_ids[np.flatnonzero(bad)], dtype=np.int64)

    def element_rows(self):
        """One row per element: its number in the file, its shape and what its orbit says."""
        for e, s in enumerate(self.element_shape.tolist()):
            yield int(self.element_ids[e]), s, self.shape_info[s]

    def as_dict(self) -> dict:
        return self._as_dict(self.degrading_elements)

    def _as_dict(self, degrading) -> dict:
        return report_dict(self, self._t.S, self._stats.classes_at_level, self._limit_classes(), degrading)

    def to_json(self) -> str:
        """``json.dumps(self.as_dict(), indent=2, ensure_ascii=False) + "\\n"``, the same text
        (:func:`report_json`); in :func:`mesh_fast.kept_heap` as the report was made (its level's
        counts and the degrading elements are made here: a large mesh's from the memory kept)."""
        from . import mesh_fast

        with mesh_fast.kept_heap(self.n_elements):
            return report_json(self._as_dict(_SPLICE), self._degrading())

    def _repr_png_(self) -> bytes:
        """The picture a notebook shows: the smallest-angle histogram at level 0, the report's
        level and in the limit (:func:`fourtle.core.png.report_picture`)."""
        from .png import report_picture

        return report_picture(self)

    def _repr_html_(self) -> str:
        from .png import report_html

        return report_html(self)

    # ------------------------------------------------------------------ CSV tables
    def csv(self, table: str) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        if table == "elements":
            w.writerow(["element", "shape", "K", "cycle_start", "ending_case", "alpha_now_deg",
                        "alpha_min_ever_deg", "alpha_max_deg", "alpha_limit_bulk_deg", "improves", "degrades"])
            t, es = self._t, self.element_shape
            o = t.off[:-1]

            def col(v):
                return v[es].tolist()

            def deg(v):
                return [f"{x:.6f}" for x in v[es].tolist()]

            w.writerows(zip(self.element_ids.tolist(), es.tolist(), col(t.K), col(t.cs), col(t.case),
                            deg(t.alpha[o]), deg(t.alpha[o + t.jmin]), deg(t.alpha[o + t.jmax]),
                            deg(t.alpha[o + t.jcyc]), col(t.improves.astype(np.int64)),
                            col(t.degrades.astype(np.int64))))
        elif table == "shapes":
            w.writerow(["shape", "a", "b", "c", "elements", "K", "cycle_start", "ending_case", "gamma_deg",
                        "beta_deg", "alpha_deg", "alpha_min_ever_deg", "alpha_max_deg"])
            for s, (t, n, i) in enumerate(zip(self.shapes, self.multiplicity, self.shape_info)):
                g, bb, al = (math.degrees(x) for x in exact.angles(t))
                w.writerow([s, *t, n, i["K"], i["cycle_start"], i["ending_case"], _f(g), _f(bb), _f(al),
                            _f(i["alpha_min_deg"]), _f(i["alpha_max_deg"])])
        elif table == "histogram":
            h = self.histogram
            w.writerow(["from_deg", "to_deg", "level_0", f"level_{self.level}", "limit_fraction"])
            for k, (lo, hi) in enumerate(zip(h["edges_deg"][:-1], h["edges_deg"][1:])):
                w.writerow([lo, hi, h["level_0"][k], h["level_m"][k], _f(h["limit_fraction"][k])])
        else:
            raise FourtleError(f"There is no mesh table {table!r}: elements, shapes or histogram.")
        return buf.getvalue()



_DIGITS3 = np.array([list(f"{i:03d}".encode()) for i in range(1000)], dtype=np.uint8)


def _join_ints(v: np.ndarray, sep: str) -> str:
    """``sep.join(map(str, v))`` for non-negative int64 ``v`` (below 10^18), by numpy: every
    number's digits (three at a time, from a table) right-aligned in a row of bytes after ``sep``,
    the leading zeros masked out."""
    v = np.asarray(v, dtype=np.int64)
    if len(v) < _JOIN_FEW or v.min() < 0 or v.max() >= 10**18:
        return sep.join(map(str, v.tolist()))
    if len(v) > 1 and bool((v[1:] >= v[:-1]).all()):
        return _join_sorted_ints(v, sep)
    chunks = -(-len(str(int(v.max()))) // 3)
    width = 3 * chunks
    sb = np.frombuffer(sep.encode("ascii"), dtype=np.uint8)
    n0 = len(sb)
    rows = np.empty((len(v), n0 + width), dtype=np.uint8)
    rows[:, :n0] = sb
    x = v.copy()
    for k in range(chunks - 1, -1, -1):
        x, r = np.divmod(x, 1000)
        rows[:, n0 + 3 * k:n0 + 3 * k + 3] = _DIGITS3[r]
    nd = np.ones(len(v), dtype=np.int64)  # digits of each number (0 has one)
    p = 10
    for _ in range(width - 1):
        nd += v >= p
        p *= 10
    keep = np.ones(rows.shape, dtype=bool)
    keep[:, n0:] = np.arange(width)[None, :] >= (width - nd)[:, None]
    keep[0, :n0] = False  # no separator before the first
    return rows[keep].tobytes().decode("ascii")


def _join_sorted_ints(v: np.ndarray, sep: str) -> str:
    """:func:`_join_ints` of ascending ``v``: the numbers of ``d`` digits are one run, written as
    rows of ``sep`` and ``d`` digits (no mask of leading zeros to apply), all in one buffer; the
    digits one column at a time from the least significant, by a division by 10 (numpy divides by a
    constant with a multiplication), a product and a difference into buffers made once (in uint32
    where the numbers fit): ~2x faster than divmod by 1000 and a table of three-digit rows."""
    sb = np.frombuffer(sep.encode("ascii"), dtype=np.uint8)
    n0 = len(sb)
    his = np.searchsorted(v, 10 ** np.arange(1, 19, dtype=np.int64), side="left").tolist() + [len(v)]
    los = [0] + his[:-1]
    sizes = [(hi - lo) * (n0 + d) for d, (lo, hi) in enumerate(zip(los, his), 1)]
    buf = np.empty(sum(sizes), dtype=np.uint8)
    small = int(v[-1]) < 2**32
    at = 0
    for d, (lo, hi) in enumerate(zip(los, his), 1):
        if hi <= lo:
            continue
        rows = buf[at:at + sizes[d - 1]].reshape(hi - lo, n0 + d)
        at += sizes[d - 1]
        rows[:, :n0] = sb
        x = v[lo:hi].astype(np.uint32 if small else np.int64)  # (a copy: divided in place below)
        q, r = np.empty_like(x), np.empty_like(x)
        for col in range(n0 + d - 1, n0 - 1, -1):
            np.floor_divide(x, 10, out=q)
            np.multiply(q, 10, out=r)
            np.subtract(x, r, out=r)
            r += 48  # (ord("0"))
            rows[:, col] = r
            x, q = q, x
    return buf[n0:].tobytes().decode("ascii")


#: a placeholder :meth:`MeshReport.to_json` writes a list in place of
_SPLICE = "fourtle:degrading-elements"


def report_dict(r, distinct_shapes: int, classes_at_level, limit_classes, degrading) -> dict:
    """The JSON object of a mesh report ``r`` (a :class:`MeshReport`, or the chunks' merged
    ``ChunkedReport``: the same fields), with the counts each holds its own way."""
    return {
        "file": r.path,
        "elements": r.n_elements,
        "skipped": [{"element": e, "reason": why} for e, why in r.skipped],
        "notes": list(r.notes),
        "distinct_shapes": distinct_shapes,
        "distinct_shapes_ever": r.distinct_shapes_ever,
        "K_max": r.K_max,
        "K_distribution": {str(k): n for k, n in r.K_distribution.items()},
        "level": r.level,
        "triangles_at_level": r.n_elements * 4**r.level,
        "classes_at_level": classes_at_level,
        "smallest_angle_deg": dict(r.smallest_angle_deg),
        "worst_element": dict(r.worst_where),
        "threshold_deg": r.threshold_deg,
        "fraction_below_threshold": {k: float(v) for k, v in r.fraction_below.items()},
        "fraction_below_threshold_exact": {k: f"{v.numerator}/{v.denominator}"
                                           for k, v in r.fraction_below.items()},
        "degrading_elements": degrading,
        "histogram": r.histogram,
        "histogram_largest": r.histogram_largest,
        "limit_classes": limit_classes,
    }


class _NotPlain(Exception):
    """A value :func:`_dumps_indented` leaves to ``json.dumps``."""


_encode_str = json.encoder.encode_basestring  # (ensure_ascii=False: json's own, the C one where built)


def _json_float(o: float) -> str:
    """json's text of a float (``allow_nan``: NaN, Infinity, -Infinity; else ``float.__repr__``)."""
    if o != o:
        return "NaN"
    if o == math.inf:
        return "Infinity"
    if o == -math.inf:
        return "-Infinity"
    return float.__repr__(o)


def _json_value(o, ind: str) -> str:
    # (the type tests in json's own order: str, None, True, False, int, float, list/tuple, dict)
    if isinstance(o, str):
        return _encode_str(o)
    if o is None:
        return "null"
    if o is True:
        return "true"
    if o is False:
        return "false"
    if isinstance(o, int):
        return int.__repr__(o)
    if isinstance(o, float):
        return _json_float(o)
    inner = ind + "  "
    if isinstance(o, (list, tuple)):
        if not o:
            return "[]"
        return "[\n" + inner + (",\n" + inner).join([_json_value(v, inner) for v in o]) + "\n" + ind + "]"
    if isinstance(o, dict):
        if not o:
            return "{}"
        items = []
        for k, v in o.items():
            if isinstance(k, str):
                pass
            elif isinstance(k, float):
                k = _json_float(k)
            elif k is True:
                k = "true"
            elif k is False:
                k = "false"
            elif k is None:
                k = "null"
            elif isinstance(k, int):
                k = int.__repr__(k)
            else:
                raise _NotPlain
            items.append(inner + _encode_str(k) + ": " + _json_value(v, inner))
        return "{\n" + ",\n".join(items) + "\n" + ind + "}"
    raise _NotPlain


def _dumps_indented(d) -> str:
    """``json.dumps(d, indent=2, ensure_ascii=False)``, the same text, by one recursive join
    (json's indenting encoder is its pure-Python one, a generator per list and dict: ~0.3 ms of a
    small mesh's report); anything but strings, numbers, booleans, None, lists, tuples and dicts
    goes to ``json.dumps`` itself (its errors and ``default``)."""
    try:
        return _json_value(d, "")
    except (_NotPlain, RecursionError):
        return json.dumps(d, indent=2, ensure_ascii=False)


#: below this many degrading elements, :func:`_join_ints` is Python's join (its numpy passes cost
#: ~0.12 ms whatever the size)
_JOIN_FEW = 400


def report_json(d: dict, degrading) -> str:
    """``json.dumps`` of a :func:`report_dict` made with ``degrading=_SPLICE``, indented, with the
    degrading elements (one per element at worst) written by a join, not by the indenting encoder
    (pure Python: ~4 µs per number): the text ``json.dumps(as_dict(), indent=2,
    ensure_ascii=False) + "\\n"`` gives."""
    text = _dumps_indented(d) + "\n"
    inner = "[\n    " + _join_ints(degrading, ",\n    ") + "\n  ]" if len(degrading) else "[]"
    return text.replace(f'"degrading_elements": "{_SPLICE}"', f'"degrading_elements": {inner}', 1)


def _f(x: float) -> str:
    return f"{x:.6f}"


def analyze_mesh(mesh, level: int = 0, *, threshold_deg: float = 20.0,
                 bins=SMALLEST_BINS, bins_largest=LARGEST_BINS) -> MeshReport:
    """The exact report of a :class:`~fourtle.io.mesh_read.TriMesh` at refinement level ``level``
    (any other level: :meth:`MeshReport.stats_at`)."""
    from . import mesh_fast

    m = check_level(level, "The level", MAX_MESH_LEVEL)
    thr = float(threshold_deg)
    if not (0.0 <= thr <= 180.0):
        raise FourtleError(f"The threshold angle {threshold_deg!r} is not between 0 and 180 degrees.")
    if mesh_fast.applies(mesh):  # float points, triples not made: decided by floats where proven
        with mesh_fast.kept_heap(len(mesh.triangles)):
            tables = mesh_fast.FastTables(mesh, bins, bins_largest, thr)
            return MeshReport(mesh, tables, tables.exact_shapes, tables.element_shape, tables.first_element, m, thr,
                              bins, bins_largest)
    return analyze_mesh_exact(mesh, m, threshold_deg=thr, bins=bins, bins_largest=bins_largest)


def analyze_mesh_exact(mesh, level: int = 0, *, threshold_deg: float = 20.0,
                       bins=SMALLEST_BINS, bins_largest=LARGEST_BINS) -> MeshReport:
    """:func:`analyze_mesh` on the exact integers throughout (object arrays; the mesh's triples are
    made if they are not): the path of meshes given with exact triples (refinements), and the
    reference the float-decided path (:mod:`.mesh_fast`) is tested against."""
    m = check_level(level, "The level", MAX_MESH_LEVEL)
    thr = float(threshold_deg)
    if not (0.0 <= thr <= 180.0):
        raise FourtleError(f"The threshold angle {threshold_deg!r} is not between 0 and 180 degrees.")
    triples = mesh.triples
    if triples is None:
        triples, degenerate = element_triples(mesh.points, mesh.triangles)
        if degenerate:
            e, why = degenerate[0]
            raise MeshError(f"Element {_grouped(int(mesh.element_ids[e]))} is degenerate: {why}.")
    index = dict.fromkeys(triples)  # the distinct triples by their hash, in the order first seen
    shapes = list(index)
    index = dict(zip(shapes, range(len(shapes))))
    element_shape = np.fromiter(map(index.__getitem__, triples), np.int64, len(triples))
    mult = np.bincount(element_shape, minlength=len(shapes))
    first_element = np.unique(element_shape, return_index=True)[1]  # shapes are numbered as first seen
    ids = np.asarray(mesh.element_ids)
    tables = _Tables(shapes, mult, first_element, ids, bins, bins_largest, thr)
    return MeshReport(mesh, tables, shapes, element_shape, first_element, m, thr, bins, bins_largest)


def _deg(t: exact.Triple) -> tuple[float, float]:
    """``(smallest, largest)`` angle of a class in degrees."""
    g, _, al = exact.angles(t)
    return math.degrees(al), math.degrees(g)


def _reference_analyze_mesh(mesh, level: int = 0, *, threshold_deg: float = 20.0,
                            bins=SMALLEST_BINS, bins_largest=LARGEST_BINS) -> dict:
    """The report's fields computed shape by shape in plain Python (the first implementation,
    kept as the reference the fast :func:`analyze_mesh` is tested against): a dict of
    :class:`MeshReport`'s fields."""
    m = check_level(level, "The level", MAX_MESH_LEVEL)
    thr = float(threshold_deg)
    if not (0.0 <= thr <= 180.0):
        raise FourtleError(f"The threshold angle {threshold_deg!r} is not between 0 and 180 degrees.")
    triples = mesh.triples
    if triples is None:
        triples, degenerate = element_triples(mesh.points, mesh.triangles)
        if degenerate:
            e, why = degenerate[0]
            raise MeshError(f"Element {_grouped(int(mesh.element_ids[e]))} is degenerate: {why}.")
    index: dict = {}
    element_shape = np.empty(len(triples), dtype=np.int64)
    shapes, mult = [], []
    for e, t in enumerate(triples):
        s = index.get(t)
        if s is None:
            s = index[t] = len(shapes)
            shapes.append(t)
            mult.append(0)
        mult[s] += 1
        element_shape[e] = s
    first_element = {}
    for e, s in enumerate(element_shape.tolist()):
        first_element.setdefault(s, e)

    cache: dict = {}  # class triple -> (smallest°, largest°, smallest-angle bin, largest-angle bin)
    bl, bg = list(bins), list(bins_largest)

    def classes(seq):
        out = []
        for t in seq:
            v = cache.get(t)
            if v is None:
                lo, hi = _deg(t)
                v = cache[t] = (lo, hi, _bin_index(lo, bl), _bin_index(hi, bg))
            out.append(v)
        return out

    orbits: list[Orbit] = []
    info = []
    ever: set = set()
    counts: dict = {}
    limit: dict = {}  # triple -> numerator over 2n
    n = len(triples)
    h0 = [0] * (len(bl) - 1)
    hm = [0] * (len(bl) - 1)
    hl = [0] * (len(bl) - 1)  # numerators over 2n
    g0 = [0] * (len(bg) - 1)
    gm = [0] * (len(bg) - 1)
    below0 = belowm = belowl = 0
    worst = {"level_0": (math.inf, None), "level_m": (math.inf, None), "limit": (math.inf, None)}
    for s, (t, w) in enumerate(zip(shapes, mult)):
        try:
            o = compute_orbit(t)
        except FourtleError as err:
            raise MeshError(f"Element {_grouped(int(mesh.element_ids[first_element[s]]))}: {err}") from None
        orbits.append(o)
        seq = o.triples
        K, cs = o.K, o.cycle_start
        ang = classes(seq)
        key = [p + q - r for p, q, r in seq]  # larger: smaller smallest angle (same area, exact)
        rk = range(K)
        jmin = max(rk, key=key.__getitem__)
        jmax = min(rk, key=key.__getitem__)
        jcyc = max(range(cs, K), key=key.__getitem__)
        top = min(m, K - 1)  # classes 0 … top are present at level m
        jm = jmin if top == K - 1 else max(range(top + 1), key=key.__getitem__)
        info.append({
            "K": K, "cycle_start": cs, "ending_case": o.ending_case, "first_nonobtuse": o.first_nonobtuse,
            "alpha_now_deg": ang[0][0], "alpha_min_deg": ang[jmin][0], "alpha_max_deg": ang[jmax][0],
            "alpha_limit_bulk_deg": ang[jcyc][0], "alpha_min_class": jmin, "alpha_max_class": jmax,
            "degrades": key[jmin] > key[0],
            "improves": key[jcyc] < key[0],
        })
        ever.update(seq)
        for name, j in (("level_0", 0), ("level_m", jm), ("limit", jmin)):
            if ang[j][0] < worst[name][0]:
                worst[name] = (ang[j][0], (s, j))
        lo, hi, bi, bj = ang[0]
        h0[bi] += w
        g0[bj] += w
        if lo < thr:
            below0 += w
        cm = counts_at(o, m) if m else (1,)
        for j in range(top + 1):
            c = cm[j]
            if not c:
                continue
            c *= w
            u = seq[j]
            counts[u] = counts.get(u, 0) + c
            lo, hi, bi, bj = ang[j]
            hm[bi] += c
            gm[bj] += c
            if lo < thr:
                belowm += c
        share = 2 * w if K - cs == 1 else w  # Corollary 11: all of it, or half each, over 2n
        for j in range(cs, K):
            u = seq[j]
            limit[u] = limit.get(u, 0) + share
            hl[ang[j][2]] += share
            if ang[j][0] < thr:
                belowl += share
    for k, v in worst.items():  # the element first holding that shape, by its number in the file
        s, j = v[1]
        worst[k] = (v[0], (int(mesh.element_ids[first_element[s]]), j))
    hl = [Fraction(v, 2 * n) for v in hl]
    belowl = Fraction(belowl, 2 * n)
    total = n * 4**m
    hist = {"edges_deg": list(bins), "level_0": h0, "level_m": hm,
            "limit_fraction": [float(x) for x in hl],
            "limit_fraction_exact": [f"{x.numerator}/{x.denominator}" for x in hl]}
    hist_l = {"edges_deg": list(bins_largest), "level_0": g0, "level_m": gm}
    return dict(
        path=getattr(mesh, "path", None), n_elements=n, element_ids=np.asarray(mesh.element_ids),
        skipped=list(getattr(mesh, "skipped", [])), notes=list(getattr(mesh, "notes", [])),
        level=m, threshold_deg=thr, shapes=shapes, multiplicity=mult, orbits=orbits,
        element_shape=element_shape, shape_info=info, distinct_shapes_ever=len(ever),
        smallest_angle_deg={k: v[0] for k, v in worst.items()},
        worst_where={k: {"element": v[1][0], "class": v[1][1]} for k, v in worst.items()},
        histogram=hist, histogram_largest=hist_l,
        fraction_below={"level_0": Fraction(below0, n), "level_m": Fraction(belowm, total), "limit": belowl},
        class_counts=counts, limit_shares=limit,
    )
