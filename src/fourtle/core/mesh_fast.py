"""The mesh report decided by floats where an error bound proves the answer (issue 20 item 1).

:func:`mesh_analysis.analyze_mesh` on a mesh read from floats (``read_mesh``, ``from_arrays``)
takes this path; its result is the exact report's, field by field and bit for bit (the tests
compare it with :func:`mesh_analysis.analyze_mesh_exact`, the object-array path).

Every element's squared edges, cross product and the orbit of its shape under 4T-LE are first
computed in floats, each value with a proven bound on its error (Shewchuk's first-stage bound for
the cross product, ``4u`` relative for a squared edge, and the bound carried through each step
``t -> sort(b, c, 2(b+c) - a)`` of the orbit).  A shape is *certain* when every decision the
report takes on it is apart from its bounds: the order of the three edges, obtuse or not at each
step and the place of the new edge, the order of the keys ``a + b - c`` within the orbit (the exact
ranks), each class's histogram bins and the threshold (more than 1e-6 degrees from every bin edge,
where the float angle is within 1e-7 degrees of the exact one).  Certain shapes whose normalized
triple ``b/a`` is apart from every other element's are distinct shapes with no integer computed;
everything else (ties, right angles, near-collinear needles, similar elements, huge or tiny
coordinates, long obtuse runs) goes to the exact integers of :mod:`mesh_analysis`.

The exact triples, the exact angles of every class (``alpha``), their sums for the mean and the
orbit triples (``trip``) are made from the exact integers only when something reads them (CSV
tables, per-element values, the GUI): the JSON report needs none of them, only the exact angle of
the few classes that may be the worst ones (:meth:`FastTables.argmin_alpha`).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading

import numpy as np

from . import exact
from . import mesh_analysis as MA
from .errors import MeshError
from .partition import f as _f
from .partition import f_arrays

_U = 2.0**-53
#: relative error bound (with room) of a float squared edge ``fl(fl(dx)² + fl(dy)²)``: 4u, taken 8u
_REL_L = 2.0**-50
#: an angle in degrees from floats is trusted when its error bound is below this …
_ANGLE_ERR = 1e-7
#: … and then decides a bin or the threshold when it is farther than this from them
_ANGLE_MARGIN = 1e-6
#: the longest obtuse run stepped in floats (longer ones: exact)
_MAX_RUN = 24
#: relative tolerance of a normalized triple's key ``b/a + φ·c/a`` (elements and classes)
_TOL_R = 2.0**-40
_PHI = 0.6180339887498949


#: meshes from this many elements are read, reported and refined locally with glibc's freed memory kept
#: (:func:`kept_heap`)
HEAP_KEPT_ELEMENTS = 2_000_000
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD, _M_MMAP_MAX = -1, -3, -4
_MALLOPT: list = []


def _mallopt():
    """glibc's ``(mallopt, malloc_trim)`` (None elsewhere, or with ``FOURTLE_KEEP_HEAP=0``), found
    among the process's own symbols (``ctypes.pythonapi``: no ``dlopen``, ~0.1 ms)."""
    if not _MALLOPT:
        f = None
        if sys.platform.startswith("linux") and os.environ.get("FOURTLE_KEEP_HEAP", "1") != "0":
            try:
                if os.confstr("CS_GNU_LIBC_VERSION"):  # glibc
                    import ctypes

                    mallopt, trim = ctypes.pythonapi.mallopt, ctypes.pythonapi.malloc_trim
                    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
                    trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
                    f = (mallopt, trim)
            except (OSError, AttributeError, ValueError):  # no such symbol or confstr name
                f = None
        _MALLOPT.append(f)
    return _MALLOPT[0]


_HEAP_SET: list = []


def keep_freed_memory() -> None:
    """From the first call on (the uniform refinement's), glibc's ``malloc`` keeps the memory numpy
    frees for the next arrays: ``mmap`` only from 32 MiB and the heap trimmed above 64 MiB (glibc's
    own dynamic threshold goes there with arrays that large; inside a :func:`kept_heap` it leaves the
    trim threshold to it, and after one with ``FOURTLE_HEAP_TRIM=0`` it does not lower it).  Else every array from 128 kB to the
    last one freed is a fresh ``mmap`` the kernel zeroes page by page (a 10 k-element level-1
    refinement's 2 MB output: ~500 page faults, a sixth of its time), and the heap is trimmed under
    the next call.  A setting of the whole process; Linux with
    glibc only; ``FOURTLE_KEEP_HEAP=0`` turns it off."""
    if _HEAP_SET:
        return
    _HEAP_SET.append(True)
    f = _mallopt()
    if f is not None:
        with _HEAP_LOCK:  # (inside a kept_heap of another thread: its end sets the trim threshold)
            f[0](_M_MMAP_THRESHOLD, 32 << 20)
            if _HEAP["depth"] == 0:
                f[0](_M_TRIM_THRESHOLD, 64 << 20)


def _madvise_calls():
    """numpy's ``(_set_madvise_hugepage, _get_madvise_hugepage)``: the switch of the huge-page advice
    it gives for arrays from 4 MiB (sets it, returns what it was) and its reading, from
    ``numpy._core.multiarray`` (numpy 2) or ``numpy.core.multiarray`` (numpy 1), the first that has
    them; ``(None, None)`` where neither does."""
    import importlib

    for name in ("numpy._core.multiarray", "numpy.core.multiarray"):
        try:
            mod = importlib.import_module(name)
        except ImportError:  # pragma: no cover  (numpy 1 has no numpy._core)
            continue
        f = getattr(mod, "_set_madvise_hugepage", None)
        if f is not None:
            return f, getattr(mod, "_get_madvise_hugepage", None)
    return None, None  # pragma: no cover


def _madvise_switch():
    """numpy's switch of its huge-page advice (:func:`_madvise_calls`), or None."""
    return _madvise_calls()[0]


def huge_page_advice():
    """Whether numpy gives its huge-page advice now (True/False), or None where it cannot say."""
    get = _madvise_calls()[1]
    return None if get is None else bool(get())


_PAGES_LOCK = threading.Lock()
_PAGES = {"depth": 0, "was": None}


@contextlib.contextmanager
def small_pages():
    """While it lasts, numpy does not ask the kernel for transparent huge pages for its arrays from
    4 MiB (the advice it gives by default where THP is ``madvise``).  On this project's machine (a
    virtual machine) the first touch of an advised 2 MiB page in a fresh process cost anything from
    0.35 to 3.9 ms (256 MiB: 44–490 ms, against 120–180 ms on 4 KiB pages; no compaction stall in
    ``/proc/vmstat``): at its slowest 0.5–1.4 s of system time in a 1 M-element report or level-2
    refinement.  Alternated, the 1 M report was faster on small pages, cold (medians 2.26 against
    2.40 s) and warm (2.13 against 2.56 s).  ``FOURTLE_HUGE_PAGES=1`` keeps numpy's advice.  The advice
    is numpy's, for the whole process: other threads' arrays meanwhile are on small pages too."""
    f = _madvise_switch() if os.environ.get("FOURTLE_HUGE_PAGES", "0") != "1" else None
    if f is None:
        yield
        return
    with _PAGES_LOCK:  # (threads: the first in turns the advice off, the last out sets it back)
        if _PAGES["depth"] == 0:
            _PAGES["was"] = f(False)
        _PAGES["depth"] += 1
    try:
        yield
    finally:
        with _PAGES_LOCK:
            _PAGES["depth"] -= 1
            if _PAGES["depth"] == 0:
                f(_PAGES["was"])


_HEAP_LOCK = threading.Lock()
_HEAP = {"depth": 0}


@contextlib.contextmanager
def kept_heap(n_elements: int):
    """While a mesh of ``n_elements`` (from :data:`HEAP_KEPT_ELEMENTS` on) is read, reported or
    refined, glibc keeps the memory numpy frees for the next whole-mesh temporary: no ``mmap`` per
    array and nothing trimmed (``M_TRIM_THRESHOLD`` -1; a finite threshold is at most 2 GiB, which a
    10 M-element report's heap passes: it was trimmed in the middle of the work), else each
    temporary above 32 MiB is fresh pages the kernel zeroes.  After it, ``mmap`` again from 32 MiB,
    the trim threshold 64 MiB and the freed memory given back (``malloc_trim``), as a program that
    is done with a large mesh should.  ``FOURTLE_HEAP_TRIM=0`` keeps it instead, for the next large
    mesh of a long batch process (the heap then never trimmed: what it keeps can grow past one
    work's peak when results stay alive between works): on this project's machine (a virtual
    machine whose freed memory goes back to the host) a page given back and taken again seconds
    later cost 4-6 µs, and a 10 M-element report's second call in a process faulted 1.4-1.5 M
    pages again (6-8.5 s of system time of 26-30 s) where with the memory kept it faults 15-55 k.
    A setting of the whole process, as :func:`keep_freed_memory` is.  Linux with glibc only;
    ``FOURTLE_KEEP_HEAP=0`` turns it all off.  Whatever the size, numpy's arrays are on small pages
    while it lasts (:func:`small_pages`).  Nested or in two threads: set by the first in, restored
    by the last out."""
    f = _mallopt() if n_elements >= HEAP_KEPT_ELEMENTS else None
    if f is None:
        with small_pages():
            yield
        return
    mallopt, trim = f
    with _HEAP_LOCK:
        if _HEAP["depth"] == 0:
            mallopt(_M_MMAP_MAX, 0)
            mallopt(_M_TRIM_THRESHOLD, -1)  # (man mallopt: -1 disables trimming completely)
        _HEAP["depth"] += 1
    try:
        with small_pages():
            yield
    finally:
        with _HEAP_LOCK:
            _HEAP["depth"] -= 1
            if _HEAP["depth"] == 0:
                mallopt(_M_MMAP_MAX, 65536)
                mallopt(_M_MMAP_THRESHOLD, 32 << 20)
                if os.environ.get("FOURTLE_HEAP_TRIM", "1") != "0":
                    mallopt(_M_TRIM_THRESHOLD, 64 << 20)
                    trim(0)
                else:  # (kept: the uniform refinement's setting would trim it above 64 MiB)
                    _HEAP_SET[:] = [True]


def _nkey(a, b, c):
    """``b/a + φ·c/a``: equal for similar triples; each float within ``3u`` relative of the exact
    ratios gives it within ``4u`` relative (both terms positive)."""
    return b / a + _PHI * (c / a)


def _all_safe(pts: np.ndarray) -> bool:
    """Whether every difference of two coordinates of ``pts`` is 0 or in the float filters' range
    (``_SAFE_LO … _SAFE_HI``), by the points alone: every ``|x| <= 2^479`` (so ``|x - y| <= 2^480``)
    and every nonzero ``|x| >= 2^-428`` (so two different coordinates are multiples of a common
    ``2^-480`` and differ by at least that, and a difference with 0 is the other)."""
    if not pts.size:
        return False
    # by the bits of |x| (ordered as |x|; NaN's above infinity's): no mask, no copy of the nonzero ones
    b = np.asarray(pts, np.float64).view(np.int64) & np.int64(0x7FFF_FFFF_FFFF_FFFF)
    if not int(b.max()) <= _BITS_HI:
        return False
    u = b.view(np.uint64)
    u -= np.uint64(1)  # 0 becomes the largest: left out of the smallest
    low = (int(u.min()) + 1) % 2**64  # the smallest nonzero |x|'s bits (0: every x is 0)
    return low == 0 or low >= _BITS_LO


_BITS_HI = int(np.float64(2.0**479).view(np.int64))
_BITS_LO = int(np.float64(2.0**-428).view(np.int64))


def edge_order(e01: np.ndarray, e12: np.ndarray, e02: np.ndarray) -> np.ndarray:
    """The order of a triangle's three float squared edges (``e01`` of its vertices 0 and 1 …),
    ``4·[e01 > e12] + 2·[e01 > e02] + [e12 > e02]`` (uint8): the top bits of the uniform refinement's
    level-1 role code, made here for :func:`element_floats` and there for its own float pass (the
    two must agree bit for bit)."""
    od = np.greater(e01, e12).view(np.uint8) << 2
    od |= np.greater(e01, e02).view(np.uint8) << 1
    od |= np.greater(e12, e02).view(np.uint8)
    return od


#: elements per block of :func:`element_floats` (its dozen temporaries stay in the cache; a mesh of
#: fewer elements is one block)
_EF_BLOCK = 16384


def element_floats(points: np.ndarray, triangles: np.ndarray, order: bool = False):
    """Per element, in floats with proven error bounds: ``L`` (T, 3) the squared edges sorted
    descending (three arrays), ``det`` the cross product
    and its bound ``det_err``, and the masks ``same`` (a repeated vertex), ``sure`` (not collinear,
    proven) and ``apart`` (the three squared edges strictly ordered, proven).  ``order``: and, last,
    the order of the unsorted squared edges ``e01, e12, e02`` (``e01`` of the vertices 0 and 1 …),
    ``4·[e01 > e12] + 2·[e01 > e02] + [e12 > e02]`` (uint8: the uniform refinement's level-1 roles).
    In blocks of :data:`_EF_BLOCK` elements written into the outputs (the temporaries stay in the
    cache and are not fresh memory; every value is computed as in one pass)."""
    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    T = len(tri)
    La, Lb, Lc, det, det_err = (np.empty(T) for _ in range(5))
    sure, apart = np.empty(T, bool), np.empty(T, bool)
    od = np.empty(T, np.uint8) if order else None
    with np.errstate(all="ignore"):
        # (each coordinate gathered once; the differences in the gathered arrays where they are free)
        px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        all_safe = _all_safe(pts[:, :2])  # (nearly always: no per-element check)
        for c0 in range(0, T, _EF_BLOCK):
            b = slice(c0, min(T, c0 + _EF_BLOCK))
            tb = tri[b]
            i0, i1, i2 = tb[:, 0], tb[:, 1], tb[:, 2]
            x0, x1, x2 = px[i0], px[i1], px[i2]
            fx01 = x1 - x0
            fx12 = np.subtract(x2, x1, out=x1)
            fx02 = np.subtract(x2, x0, out=x2)
            y0, y1, y2 = py[i0], py[i1], py[i2]
            fy01 = y1 - y0
            fy12 = np.subtract(y2, y1, out=y1)
            fy02 = np.subtract(y2, y0, out=y2)
            del x0, y0
            if all_safe:
                safe = None
            else:
                safe = np.ones(len(tb), dtype=bool)
                for v in (fx01, fy01, fx02, fy02, fx12, fy12):
                    av = np.abs(v)
                    safe &= (av == 0) | ((av >= MA._SAFE_LO) & (av <= MA._SAFE_HI))
            left, right = fx01 * fy02, fy01 * fx02
            d = np.subtract(left, right, out=det[b])
            np.abs(left, out=left)
            np.abs(right, out=right)
            e = np.add(left, right, out=det_err[b])
            e *= MA._CCW_BOUND
            s = np.greater(np.abs(d, out=left), e, out=sure[b])
            del right
            if safe is not None:
                s &= safe
            x = np.multiply(fx12, fx12, out=fx12)
            x += np.multiply(fy12, fy12, out=fy12)
            y = np.multiply(fx02, fx02, out=fx02)
            y += np.multiply(fy02, fy02, out=fy02)
            z = np.multiply(fx01, fx01, out=fx01)
            z += np.multiply(fy01, fy01, out=fy01)
            if order:  # (x, y, z: e12, e02, e01)
                od[b] = edge_order(z, x, y)
            # a sorting network: values moved, none rounded
            a, bb, c = La[b], Lb[b], Lc[b]
            m1 = np.maximum(x, y, out=left)
            n1 = np.minimum(x, y, out=x)
            np.maximum(m1, z, out=a)
            t = np.minimum(m1, z, out=m1)
            np.maximum(n1, t, out=bb)
            np.minimum(n1, t, out=c)
            p = np.greater(np.subtract(a, bb, out=y), np.multiply(a, MA._LEN_REL, out=z), out=apart[b])
            p &= np.greater(np.subtract(bb, c, out=y), np.multiply(bb, MA._LEN_REL, out=z))
            if safe is not None:
                p &= safe
    # a repeated vertex makes a squared edge 0 (or NaN): the vertices compared there only
    same = np.zeros(T, bool)
    q = np.flatnonzero(~(Lc > 0))
    if q.size:
        tq = tri[q]
        same[q] = (tq[:, 0] == tq[:, 1]) | (tq[:, 1] == tq[:, 2]) | (tq[:, 0] == tq[:, 2])
    if order:
        return (La, Lb, Lc), det, det_err, same, sure, apart, od
    return (La, Lb, Lc), det, det_err, same, sure, apart


def degenerate_elements(points, triangles, floats=None) -> list:
    """The ``(e, reason)`` pairs of :func:`mesh_analysis.element_triples` without its triples:
    collinear by the float filter where it proves the answer, by exact integers elsewhere."""
    tri = np.asarray(triangles, dtype=np.int64)
    if floats is None:
        floats = element_floats(points, tri)
    _, _, _, same, sure, _ = floats[:6]
    if sure.all() and not same.any():  # (nearly always: no mask made)
        return []
    flat = same.copy()
    q = np.flatnonzero(~sure & ~same)
    if len(q):
        sub_pts, sub_tri = _submesh(points, tri[q])
        X, Y = _grid_xy(sub_pts)
        j0, j1, j2 = sub_tri[:, 0], sub_tri[:, 1], sub_tri[:, 2]
        x0, y0 = X[j0], Y[j0]
        cross = (X[j1] - x0) * (Y[j2] - y0) - (Y[j1] - y0) * (X[j2] - x0)
        flat[q[(cross == 0).astype(bool)]] = True
    out = []
    for e in np.flatnonzero(flat).tolist():
        if same[e]:
            v = tri[e]
            p = int(v[0]) if v[0] in (v[1], v[2]) else int(v[1])
            out.append((e, f"two of its vertices are the same point ({MA._grouped(p)})"))
        else:
            out.append((e, "its vertices are collinear"))
    return out


def _grid_xy(pts):
    ints = MA._grid_objects(np.asarray(pts, dtype=np.float64)[:, :2])
    return ints[0::2], ints[1::2]


def _submesh(points, tri):
    """The points ``tri`` uses and ``tri`` renumbered onto them."""
    pts = np.asarray(points, dtype=np.float64)
    used, inv = np.unique(tri.ravel(), return_inverse=True)
    return pts[used], inv.reshape(-1, 3).astype(np.int64)


def exact_triples(points, triangles, elements) -> list:
    """The reduced triples of ``elements`` (:func:`mesh_analysis.element_triples` on them only:
    the reduced triple does not depend on the grid)."""
    elements = np.asarray(elements, dtype=np.int64)
    if not len(elements):
        return []
    if len(elements) <= _FEW:
        few = _few_triples(points, triangles, elements)
        if few is not None:
            return few
    sub_pts, sub_tri = _submesh(points, np.asarray(triangles, dtype=np.int64)[elements])
    return MA.element_triples(sub_pts, sub_tri)[0]


#: up to this many elements, :func:`exact_triples` steps them in Python (numpy's ~60 calls on small
#: object arrays cost ~0.5 ms whatever their size, + ~4 µs an element; ~6 µs an element here)
_FEW = 128


def few_squared_edges(points, triangles, elements):
    """The exact squared edges ``(e01, e12, e02)`` (``e01`` of the vertices 0 and 1 …) of a few
    elements, one at a time on Python integers: each element's six coordinates ``M·2^k`` (``M`` the
    53-bit significand, by ``frexp`` for all at once) on the element's own grid ``2^kmin``
    (``M << (k - kmin)``), so each element's three are its true ones times one power of 4 (their
    order and ratios do not depend on the grid).  None if one of them is degenerate or a coordinate
    is not finite (then :func:`mesh_analysis.element_triples` says how)."""
    pts = np.asarray(points, dtype=np.float64)
    v = pts[np.asarray(triangles, dtype=np.int64)[elements]][:, :, :2].reshape(-1, 6)
    if not np.isfinite(v).all():  # (no grid: the arrays' path says how; the readers refuse them first)
        return None
    m, e = np.frexp(v)
    M = np.ldexp(m, 53).astype(np.int64)  # v = M·2^(e-53), exact
    k = e.astype(np.int64)
    zero = M == 0
    k[zero] = np.iinfo(np.int64).max  # (a zero is on every grid)
    sh = k - k.min(axis=1, keepdims=True)
    sh[zero] = 0
    out = []
    for row, srow in zip(M.tolist(), sh.tolist()):
        x0, y0, x1, y1, x2, y2 = [n << q for n, q in zip(row, srow)]
        ux, uy, vx, vy = x1 - x0, y1 - y0, x2 - x0, y2 - y0
        if ux * vy == uy * vx:  # (collinear, or a repeated vertex)
            return None
        wx, wy = x2 - x1, y2 - y1
        out.append((ux * ux + uy * uy, wx * wx + wy * wy, vx * vx + vy * vy))
    return out


def _few_triples(points, triangles, elements):
    """:func:`exact_triples` of a few elements: their :func:`few_squared_edges`, sorted, divided by
    their gcd (the reduced triple does not depend on the grid); None where that is None."""
    edges = few_squared_edges(points, triangles, elements)
    if edges is None:
        return None
    out = []
    gcd = math.gcd
    for c, a, b in edges:  # (e01, e12, e02)
        if a < b:  # (exact.sort_desc, inlined)
            a, b = b, a
        if b < c:
            b, c = c, b
            if a < b:
                a, b = b, a
        g = gcd(a, b, c)
        out.append((a // g, b // g, c // g))
    return out


#: the prime of :func:`shape_hash` (products of two residues fit an int64)
_P = 2**31 - 1
_POW2: list = []


def _pow2(n: int) -> np.ndarray:
    """``2^k mod _P`` for ``k < n``."""
    if len(_POW2) < n:
        v = pow(2, len(_POW2), _P)
        for _ in range(len(_POW2), n):
            _POW2.append(v)
            v = v * 2 % _P
    return np.array(_POW2[:n], dtype=np.int64)


def _residues(v: np.ndarray) -> np.ndarray:
    """``n_i mod _P`` for the integers ``n_i`` of :func:`mesh_analysis.grid` (``v_i = n_i·2^kmin``
    with one ``kmin``; any common ``kmin`` does: the invariants below do not depend on the scale).
    From the float bits (significand and exponent fields: no ``frexp``), subnormals by ``frexp``."""
    v = np.ascontiguousarray(v, dtype=np.float64)
    bits = v.view(np.int64)
    ex = bits >> 52
    ex &= 0x7FF
    nz = ex > 0
    M = bits & _SIGNIFICAND
    if not nz.all() and (M[~nz] != 0).any():  # subnormal values
        return _residues_frexp(v)
    if not nz.any():
        return np.zeros(len(v), dtype=np.int64)
    M |= 1 << 52  # v = ±M·2^(ex - 1075), exact (M = 0 where v = 0, below)
    kmin = int(ex[nz].min())
    ex -= kmin  # (the shifts, where v != 0)
    ex[~nz] = 0
    M[~nz] = 0
    r = _modp(_modp(M) * _pow2(int(ex.max()) + 1)[ex])
    return np.where(bits < 0, _modp(_P - r), r)


_SIGNIFICAND = (1 << 52) - 1


def _residues_frexp(v: np.ndarray) -> np.ndarray:
    """:func:`_residues` by ``frexp`` (subnormals too)."""
    m, e = np.frexp(np.asarray(v, dtype=np.float64))
    M = np.ldexp(m, 53).astype(np.int64)  # v = M·2^(e-53), exact
    k = e.astype(np.int64) - 53
    nz = M != 0
    if not nz.any():
        return np.zeros(len(M), dtype=np.int64)
    s = np.where(nz, k - k[nz].min(), 0)
    r = _modp(_modp(np.abs(M)) * _pow2(int(s.max()) + 1)[s])
    return np.where(M < 0, _modp(_P - r), r)


#: from this many entries :func:`_modp` reduces by shifts (1 428 elements' shape_hash: the same 1.5 ms)
_MODP_MIN = 4096


def _modp(x):
    """``x % _P`` of an int64 array ``0 <= x < 2^63``: as ``_P = 2^31 - 1`` and ``2^31 ≡ 1``,
    ``x ≡ (x & _P) + (x >> 31)``; twice (under ``3·2^31``, then ``_P + 2``) and one subtraction give
    the residue ``%`` gives, with no division (numpy's int64 ``%`` divides: a 15 000-element
    ``shape_hash`` 10.1 -> 7.0 ms); below :data:`_MODP_MIN` entries ``%`` itself (one call, not
    seven: no faster there)."""
    x = np.asarray(x)
    if x.ndim == 0 or x.size < _MODP_MIN:
        return x % _P
    r = np.bitwise_and(x, _P)
    r += x >> 31
    t = np.bitwise_and(r, _P)
    r >>= 31
    t += r
    np.subtract(t, _P, out=t, where=t >= _P)
    return t


def _mulmod(x, y):
    return _modp(x * y)


def _invmod(x: np.ndarray) -> np.ndarray:
    """``x^(P-2) mod P`` (the inverse where ``x != 0``), by squaring."""
    out = np.ones_like(x)
    base = x % _P
    e = _P - 2
    while e:
        if e & 1:
            out = _mulmod(out, base)
        base = _mulmod(base, base)
        e >>= 1
    return out


#: up to this many entries, :func:`_invmod_batch` takes Python's ``pow`` of each
_INV_FEW = 64


def _invmod_batch(x: np.ndarray) -> np.ndarray:
    """:func:`_invmod` of every entry (``x`` in ``0 … P-1``; 0 stays 0) by a product tree: the
    products of pairs, of pairs of pairs … up to one number, one inversion of it, and the inverses
    back down (``1/u = v·(1/uv)``): three multiplications per entry instead of sixty."""
    x = np.asarray(x, dtype=np.int64)
    if len(x) <= _INV_FEW:  # (a few: one pow each; the tree's ~6 numpy calls per level cost more)
        return np.array([pow(v, _P - 2, _P) if v else 0 for v in x.tolist()], dtype=np.int64).reshape(x.shape)
    z = x == 0
    v = np.where(z, 1, x)
    levels = []
    while len(v) > 1:
        if len(v) % 2:
            v = np.concatenate([v, [1]])
        levels.append(v)
        v = _modp(v[0::2] * v[1::2])
    inv = np.array([pow(int(v[0]), _P - 2, _P)], dtype=np.int64) if len(v) == 1 else _invmod(v)  # (one number)
    for lv in reversed(levels):
        inv = inv[:len(lv) // 2]  # (the padding's 1 left out)
        up = np.empty(len(lv), dtype=np.int64)
        up[0::2] = _modp(inv * lv[1::2])
        up[1::2] = _modp(inv * lv[0::2])
        inv = up
    inv = inv[:len(x)]
    inv[z] = 0
    return inv


def shape_hash(points, triangles) -> np.ndarray:
    """Per element, ``(e2/e1², e3/e1³) mod P`` packed in one int64, with ``e1, e2, e3`` the
    elementary symmetric functions of its exact squared edges (on the grid of its float points):
    similar elements (equal reduced triples) have equal values, whatever the order of their edges;
    distinct shapes almost never do (then the integers decide).  ``-1`` where ``e1 ≡ 0`` (also
    where ``P`` divides the element's scale: all three ≡ 0).  Any common grid does: the values
    do not change when every squared edge is multiplied by the same power of 2 (``P`` is odd)."""
    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    kx = _residues(np.concatenate([pts[:, 0], pts[:, 1]]))  # x and y on one grid
    X, Y = kx[: len(pts)], kx[len(pts):]
    L = []
    for p, q in ((i1, i2), (i0, i2), (i0, i1)):
        dx, dy = _modp(X[q] - X[p] + _P), _modp(Y[q] - Y[p] + _P)  # (residues: the differences above -P)
        dx *= dx
        dy *= dy
        dx += dy  # (below 2^63)
        L.append(_modp(dx))
    return similarity_invariant(*L)


def similarity_invariant(a, b, c) -> np.ndarray:
    """``(e2/e1², e3/e1³) mod P`` of residues ``a, b, c`` (int64 arrays of squared edges mod
    ``_P``) packed in one int64, ``-1`` where ``e1 ≡ 0``: a function of the multiset ``{a, b, c}``
    up to a common factor not divisible by ``P`` (:func:`shape_hash`, and the chunks' merge)."""
    e1 = _modp(a + b + c)
    e2 = _modp(_mulmod(a, b) + _mulmod(b, c) + _mulmod(c, a))
    e3 = _mulmod(_mulmod(a, b), c)
    i1 = _invmod_batch(e1)
    i2 = _mulmod(i1, i1)
    return np.where(e1 == 0, -1, _mulmod(e2, i2) * _P + _mulmod(e3, _mulmod(i2, i1)))


def _uniq(v: np.ndarray) -> np.ndarray:
    """``np.unique(v)`` of an int array by one sort (``np.unique`` without ``return_*`` imports
    ``numpy.ma``: ~50 ms in a fresh process)."""
    s = np.sort(np.asarray(v).ravel())
    if len(s) < 2:
        return s
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


#: up to this many classes, their exact triples and angles are made one at a time on Python integers
#: (:meth:`FastTables._class_triples`, :meth:`FastTables._exact_alpha_of`), and the distinct classes'
#: candidates go to the exact comparison without the filters (:attr:`FastTables.uid`)
_FEW_CLASSES = 48


def _repeated(h: np.ndarray) -> np.ndarray:
    """Mask of the entries of ``h`` whose value another entry holds too (``np.unique``'s counts
    above 1, by one sort: no inverse made)."""
    o = np.argsort(h)
    hs = h[o]
    eq = hs[1:] == hs[:-1]
    dup = np.zeros(len(h), dtype=bool)
    dup[1:] |= eq
    dup[:-1] |= eq
    out = np.empty(len(h), dtype=bool)
    out[o] = dup
    return out


def _tuples(lst) -> np.ndarray:
    """An object array of the tuples of ``lst`` (one entry each)."""
    return np.fromiter(lst, dtype=object, count=len(lst))


def _value_order(r: np.ndarray) -> np.ndarray:
    """An order sorting ``r`` (ties in any order), as ``np.argsort(r)``, by a sort of values: the
    bits of a positive float, in order as integers, shifted left of the entry's number in one
    uint64 (a value sort, ~4x faster than an argsort; sorted as float64, see below); entries sharing
    the high bits (values within ``2^-(52-s)`` relative, ``s`` the bits of the number) are sorted
    again by value."""
    n = len(r)
    if n < 4096:
        return np.argsort(r)
    s = int(n - 1).bit_length()
    with np.errstate(invalid="ignore"):
        positive = bool((r > 0).all()) and bool(np.isfinite(r).all())
    if not positive or s > 40:
        return np.argsort(r)
    sh = np.uint64(s)
    pk = np.ascontiguousarray(r, dtype=np.float64).view(np.uint64) >> sh
    pk <<= sh
    pk |= np.arange(n, dtype=np.uint64)
    # sorted as the float64 of the same bits: non-negative and finite (r's sign and exponent kept),
    # in order as floats exactly as in order as integers, and numpy sorts float64 faster than
    # uint64 (1.5x here)
    pk.view(np.float64).sort()
    o = (pk & np.uint64((1 << s) - 1)).astype(np.int64)
    pk >>= sh
    tie = pk[1:] == pk[:-1]
    if tie.any():  # the groups of equal high bits: sorted by the values themselves
        m = np.zeros(n, dtype=bool)
        m[1:] |= tie
        m[:-1] |= tie
        pos = np.flatnonzero(m)
        sub = o[pos]
        # (by value alone: the groups' high bits are in the order of their values, so one sort by
        # value keeps the groups where they are and sorts each)
        o[pos] = sub[np.argsort(r[sub])]
    return o


def _close_runs(r: np.ndarray, runs: bool = False):
    """Mask of the entries whose value ``r`` (finite, > 0) is within a relative ``4·_TOL_R`` of a
    neighbour's in sorted order: all entries with equal exact values whose floats are within
    ``_TOL_R`` relative of them are in it (a run of small gaps holds every value between two).
    With ``runs``, also each entry's run number (equal exact values: the same run)."""
    n = len(r)
    out = np.zeros(n, dtype=bool)
    run = np.zeros(n, dtype=np.int64)
    if n < 2:
        return (out, run) if runs else out
    o = _value_order(r)  # (any order sorting the values: the mask and the run numbers depend on them only)
    rs = r[o]
    with np.errstate(invalid="ignore"):
        close = (rs[1:] - rs[:-1]) <= 4 * _TOL_R * rs[1:]
    out[o[1:][close]] = True
    out[o[:-1][close]] = True
    if runs:
        run[o] = np.concatenate([[0], np.cumsum(~close)])
        return out, run
    return out


def _take(i, *arrays) -> list:
    """``[x[m] for x in arrays]`` for the mask ``m`` whose ``np.flatnonzero`` is ``i``: the same
    entries by ``np.take`` (boolean indexing with a mask of scattered entries is ~4x slower than a
    ``flatnonzero`` and a ``take``: its loop branches on each entry)."""
    return [np.take(x, i, axis=0) for x in arrays]


def _float_orbits(a, b, c, E):
    """The orbits of shapes given by float triples ``a > b > c`` with absolute error bound ``E``,
    as long as every decision is proven.  Returns per shape ``ok, K, cs, N, case`` and the classes
    ``(a, b, c, E, shape, j)`` (flat, unsorted; only those of ``ok`` shapes are meaningful, the
    others have ``K`` 0)."""
    F = len(a)
    ok = np.ones(F, dtype=bool)
    K = np.zeros(F, dtype=np.int64)
    cs = np.zeros(F, dtype=np.int64)
    N = np.zeros(F, dtype=np.int64)
    case = np.zeros(F, dtype=np.int64)
    rows = []
    idx = np.arange(F, dtype=np.int64)
    newlarge = np.zeros(F, dtype=bool)
    j = 0
    with np.errstate(all="ignore"):
        while len(idx):
            rows.append((a, b, c, E, idx, j))
            s = a - (b + c)
            err = 4 * E + 2.0**-49 * (a + b + c)
            acute, obtuse = s < -err, s > err
            not_ok = np.flatnonzero(~(acute | obtuse))
            if len(not_ok):
                ok[idx[not_ok]] = False  # a right angle or too close to one: exact
            ia = np.flatnonzero(acute)
            if len(ia):
                fi = idx[ia]
                N[fi] = j
                if j:
                    back = newlarge[ia]
                    case[fi] = np.where(back, 1, 3)
                    K[fi] = j + 1 + ~back
                    cs[fi] = np.where(back, j - 1, j)
                    three = ~back
                else:  # (at the start no shape comes back: every acute one has three classes)
                    case[fi], K[fi], cs[fi] = 3, j + 2, j
                    three = None
                if three is None or three.any():  # t_{N+1} = (2(b+c) - a, b, c): its new edge the longest (acute)
                    if three is None:
                        fi3 = fi
                    else:
                        i3 = np.flatnonzero(three)
                        ia, fi3 = ia[i3], fi[i3]
                    fa, fb, fc, fE = _take(ia, a, b, c, E)
                    d = 2 * (fb + fc) - fa
                    rows.append((d, fb, fc, np.maximum(fE, 5 * fE + 2.0**-49 * (2 * (fb + fc) + fa)),
                                 fi3, j + 1))
            idx, a, b, c, E = _take(np.flatnonzero(obtuse), idx, a, b, c, E)
            if not len(idx):
                break
            if j + 1 > _MAX_RUN:
                ok[idx] = False
                break
            d = 2 * (b + c) - a
            Ed = 5 * E + 2.0**-49 * (2 * (b + c) + a)
            tol = Ed + E
            sure = (np.abs(d - b) > tol + 2.0**-50 * (d + b)) & (np.abs(d - c) > tol + 2.0**-50 * (d + c)) & (d > 0)
            not_ok = np.flatnonzero(~sure)
            if len(not_ok):
                ok[idx[not_ok]] = False
            idx, a, b, c, d, E, Ed = _take(np.flatnonzero(sure), idx, a, b, c, d, E, Ed)
            gb, gc = d > b, d > c
            newlarge = gb
            a, b, c = np.where(gb, d, b), np.where(gb, b, np.where(gc, d, c)), np.where(gc, c, d)
            E = np.maximum(E, Ed)
            j += 1
    if not rows:  # no shape to step
        e, i = np.zeros(0), np.zeros(0, dtype=np.int64)
        rows.append((e, e, e, e, i, 0))
    A = np.concatenate([r[0] for r in rows])
    B = np.concatenate([r[1] for r in rows])
    C = np.concatenate([r[2] for r in rows])
    EE = np.concatenate([r[3] for r in rows])
    sh = np.concatenate([r[4] for r in rows])
    jj = np.repeat(np.array([r[5] for r in rows], dtype=np.int64), [len(r[4]) for r in rows])
    # (the rows of shapes not ``ok`` are kept: their ``K`` is 0, and the caller masks them out)
    return ok, K, cs, N, case, (A, B, C, EE, sh, jj)


def _ranks(key, Ek, sh, jj, K, lead: bool = False):
    """Per class, the rank of its key within its orbit and whether it is proven apart from every
    other key of the orbit (then the float ranks are the exact ones).  Orbits of 2 classes (nearly
    all) and longer ones apart, each on a dense (orbits × classes) table.  ``lead``: the first
    ``len(K)`` rows are class 0 of shapes ``0, 1, …`` in order (as :func:`_float_orbits` makes them)."""
    rank = np.zeros(len(key), dtype=np.int64)
    ok = np.ones(len(key), dtype=bool)
    Kr = K[sh]
    two = Kr == 2
    if two.any():  # the two classes of an orbit: their row numbers by shape, then one comparison
        s2 = np.flatnonzero(K == 2)
        if lead:  # class 0 of shape s in row s: only the rows after those are placed
            F = len(K)
            p = np.zeros(F, dtype=np.int64)
            r2 = F + np.flatnonzero(two[F:])
            p[sh[r2]] = r2
            p0, p1 = s2, p[s2]
        else:
            p = np.zeros(2 * len(K), dtype=np.int64)
            r2 = np.flatnonzero(two)
            p[2 * sh[r2] + jj[r2]] = r2
            p0, p1 = p[2 * s2], p[2 * s2 + 1]
        gt = key[p1] > key[p0]
        rank[p1], rank[p0] = gt, ~gt
        with np.errstate(invalid="ignore"):
            sep = np.abs(key[p1] - key[p0]) > (Ek[p0] + Ek[p1]) * (1 + 2.0**-40)
        ok[p0], ok[p1] = sep, sep
    for rows in (np.flatnonzero(Kr == 1), np.flatnonzero(Kr > 2)):
        if not len(rows):
            continue
        s_, j_ = sh[rows], jj[rows]
        if len(rows) < len(key):  # (np.unique's inverse, by one sort of the values and a search)
            u = _uniq(s_)
            loc = np.searchsorted(u, s_)
        else:
            u, loc = None, s_
        n, width = (len(u) if u is not None else int(K.shape[0])), int(j_.max()) + 1
        M = np.full((n, width), np.inf)
        EM = np.zeros((n, width))
        M[loc, j_] = key[rows]
        EM[loc, j_] = Ek[rows]
        k = key[rows][:, None]
        Mi = M[loc]
        rank[rows] = (Mi < k).sum(axis=1)
        with np.errstate(invalid="ignore"):
            sep = np.abs(Mi - k) > (EM[loc] + Ek[rows][:, None]) * (1 + 2.0**-40)
        sep[np.arange(len(rows)), j_] = True
        ok[rows] = sep.all(axis=1)
    return rank, ok


def _angles(y, Ey, x, Ex, *, y_abs=None, e_sum=None):
    """``degrees(atan2(y, x))`` for ``y >= 0`` and a bound on its error (first order: ``(|Δx| +
    |Δy|)/|(x, y)|`` radians, plus the float evaluation).  ``y_abs`` (``|y|``) and ``e_sum`` (``Ex +
    Ey``) may be given, made once for two calls.

    The angle is ``90° - degrees(atan(x/y))`` (``atan2(y, x)`` for ``y >= 0``, ``y = 0`` included:
    ``x/0 = ±inf``), a quarter of ``arctan2``'s cost (glibc's ``atan2`` is a slow correctly rounded
    one): ``x/y`` within ``u`` relative moves ``atan`` by at most ``u/2`` radians, ``atan`` is within
    one ulp (of at most π/2) and the product with ``fl(180/π)`` and the sum with 90 round within
    ``u·90°`` each: under 1e-13° in all, which the ``1e-12`` degrees added covers (as it covered
    ``arctan2``'s own error).  Where the ratio is not a number (``x = y = 0``, both infinite,
    NaN), ``arctan2`` itself."""
    with np.errstate(all="ignore"):
        deg = np.divide(x, y)
        np.arctan(deg, out=deg)
        deg *= -MA._RAD2DEG
        deg += 90.0
        bad = np.flatnonzero(np.isnan(deg))
        if len(bad):
            deg[bad] = np.degrees(np.arctan2(np.take(y, bad), np.take(x, bad)))
        # max(|x|, |y|) <= hypot(x, y): a bound as valid, at a third of the cost (no overflow either);
        # in place, (1 + 2^-20) covering the roundings in any order
        m = np.abs(x)
        np.maximum(m, np.abs(y) if y_abs is None else y_abs, out=m)
        err = np.add(Ex, Ey) if e_sum is None else e_sum.copy()
        err /= m
        del m
        err *= MA._RAD2DEG * (1 + 2.0**-20)
        err += 1e-12
    return deg, err


def _bins_sure(deg, err, edges):
    """The bin of each angle and whether it is proven (far from every edge, error small)."""
    e = np.asarray(edges, dtype=np.float64)
    n = len(e)
    step = float(e[1] - e[0]) if n >= 2 else 0.0
    if n >= 3 and step >= 1 and np.array_equal(e, e[0] + step * np.arange(n)) and np.all(e == np.round(e)):
        # equal integer steps (the default bins): in steps from the first edge, q = (deg - e0)/step;
        # the bin is floor(q) clipped to the bins (searchsorted's count below e0 and from the last
        # edge on), proven when q is farther than the margin from the nearest edges below and above
        # it (floor(q) and floor(q) + 1 clipped to the edges: beyond the bins, the end edge).  The 1e-12
        # steps added to the margin make the proven angles a subset of the edge-by-edge test's (a few
        # within 1e-12 steps of the margin are left to the integers); the roundings of q and of the
        # distances (~1e-13 relative to |deg - e0|) are far inside the margin itself (1e-6 degrees,
        # ten times the angle's own error bound), so a proven bin is the exact angle's
        with np.errstate(invalid="ignore"):
            q = np.subtract(deg, e[0])
            q /= step
            f = np.floor(q)
            lo = np.fmin(f, n - 2)  # (NaN: n - 2, its angle not proven below)
            np.fmax(lo, 0, out=lo)
            j = lo.astype(np.int64)
            mg = _ANGLE_MARGIN / step + 1e-12
            ok = err < _ANGLE_ERR
            for k in (0, 1):  # the edge below, then the one above
                np.add(f, k, out=lo)
                np.clip(lo, 0, n - 1, out=lo)
                lo -= q
                np.abs(lo, out=lo)
                ok &= lo > mg
        return j, ok
    j = np.searchsorted(e, deg, side="right")  # the bin + 1, in 0 … len(e)
    ext = np.concatenate([e[:1], e, e[-1:]])  # ext[j] = e[clip(j - 1)], ext[j + 1] = e[clip(j)]
    t = np.empty(len(deg))  # (one buffer for both distances)
    far = np.empty(len(deg), dtype=bool)
    with np.errstate(invalid="ignore"):
        ok = err < _ANGLE_ERR
        for edge in (ext, ext[1:]):
            np.take(edge, j, out=t)
            np.subtract(deg, t, out=t)
            np.abs(t, out=t)
            np.greater(t, _ANGLE_MARGIN, out=far)
            ok &= far
    j -= 1
    np.maximum(j, 0, out=j)
    np.minimum(j, len(e) - 2, out=j)
    return j, ok


#: shapes per block of the float pipeline (:func:`_float_block`): its arrays stay in the cache
_BLOCK = 1 << 15


def _float_block(a, b, c, det, det_err, bins, bins_largest, thr):
    """The float decisions of shapes given by their sorted float squared edges ``a > b > c``, the
    cross products ``det`` and their bounds (own arrays: changed in place).  Returns ``ok`` per shape
    (every decision proven), ``(K, cs, N, case)`` per shape, and per class ``(sh, jj, rank, bs, bg,
    below, alpha, alpha's bound, b/a + φ·c/a, that key's bound small enough, a + φ·c)``."""
    ok, K, cs, N, case, (A, B, C, E, sh, jj) = _float_orbits(a, b, c, _REL_L * a)
    # per class: keys (exact ranks), angles, bins, threshold
    with np.errstate(all="ignore"):
        # (per shape, then gathered: the same values with fewer passes over the classes)
        np.abs(det, out=det)
        det *= 2
        y = det[sh]  # (>= 0: its own absolute value)
        det_err *= 2
        det_err *= 1 + 2.0**-40
        Ey = det_err[sh]
        Ek = np.add(A, B)
        key = np.subtract(Ek, C)
        Ek += C
        Ek *= 2.0**-49
        Ek += 3 * E
        xg = np.add(B, C)
        xg -= A
        e_sum = np.add(Ek, Ey)
        del Ey
    alpha, ea = _angles(y, None, key, Ek, y_abs=y, e_sum=e_sum)
    gamma, eg = _angles(y, None, xg, Ek, y_abs=y, e_sum=e_sum)
    del y, e_sum, xg
    bs, oks = _bins_sure(alpha, ea, bins)
    bg, okg = _bins_sure(gamma, eg, bins_largest)
    del gamma, eg
    okc = oks
    okc &= okg
    with np.errstate(invalid="ignore"):
        near = np.subtract(alpha, thr)
        np.abs(near, out=near)
        okc &= near > _ANGLE_MARGIN
        del near
        below = alpha < thr
    rk, gap_ok = _ranks(key, Ek, sh, jj, K, lead=True)  # the exact ranks where the keys are proven apart
    okc &= gap_ok
    ok[sh[~okc]] = False
    with np.errstate(all="ignore"):
        nk = _nkey(A, B, C)
        tol_ok = (E / C + E / A + 8 * _U) < _TOL_R / 2
        fa = A + _PHI * C
    return ok, (K, cs, N, case), [sh, jj, rk, bs, bg, below, alpha, ea, nk, tol_ok, fa]


class FastTables(MA._Tables):
    """:class:`mesh_analysis._Tables` of a mesh of float points, certain shapes from floats (see the
    module); the exact angles ``alpha``, their sums ``A_sum`` and the triples ``trip`` are made
    from the exact integers when first read."""

    def __init__(self, mesh, bins, bins_largest, thr):
        pts = np.asarray(mesh.points, dtype=np.float64)
        tri = np.asarray(mesh.triangles, dtype=np.int64)
        ids = np.asarray(mesh.element_ids)
        self._pts, self._tri, self._ids = pts, tri, ids
        self._bins_args = (list(bins), list(bins_largest), thr)
        T = len(tri)
        fl = mesh.__dict__.pop("_floats", None) or element_floats(pts, tri)  # (from_arrays made them)
        Ls, det, det_err, same, sure, apart = fl
        if (same | ~sure).any():
            deg = degenerate_elements(pts, tri, fl)
            if deg:
                e, why = deg[0]
                raise MeshError(f"Element {MA._grouped(int(ids[e]))} is degenerate: {why}.")
        with np.errstate(all="ignore"):
            La, Lb, Lc = Ls
            r1 = _nkey(La, Lb, Lc)
        # the floats stand for the sorted exact edges (sorting moves no entry by more than the
        # largest error), ties between edges or not
        eligible = sure & np.isfinite(r1) & (r1 > 0)
        # distinct shapes: an element whose normalized triple is apart from every other's is a
        # shape of its own; the others by a similarity invariant of their exact squared edges
        # modulo a prime (similar elements, equal invariants), and those sharing one by the integers
        rest = np.flatnonzero(~eligible)
        t_rest = exact_triples(pts, tri, rest)
        if len(rest):  # their normalized triple from the integers (correctly rounded ratios)
            r1 = r1.copy()
            r1[rest] = [q / p + _PHI * (v / p) for p, q, v in t_rest]
        ci = np.flatnonzero(_close_runs(r1) | ~eligible)
        h = shape_hash(pts, tri[ci])
        share = _repeated(h)
        if (h < 0).any():  # P divides a sum of squared edges (or a scale): the integers for all
            share[:] = True
        more = np.setdiff1d(ci[share], rest, assume_unique=True)
        es = np.concatenate([rest, more])
        trips = t_rest + exact_triples(pts, tri, more)
        o = np.argsort(es, kind="stable")
        es = es[o]
        trips = [trips[i] for i in o.tolist()]
        # shapes numbered as first seen: an element's shape is that of the first with its triple
        rep = np.arange(T, dtype=np.int64)
        if len(es):
            first: dict = {}
            rep[es] = [first.setdefault(t, e) for t, e in zip(trips, es.tolist())]
        is_first = rep == np.arange(T)
        first_element = np.flatnonzero(is_first)
        sid = np.cumsum(is_first) - 1
        element_shape = sid[rep]
        S = len(first_element)
        w = np.bincount(element_shape, minlength=S)
        self.element_shape, self.first_element = element_shape, first_element
        fm = is_first[es]
        self._xs = np.full(S, None, dtype=object)  # the shapes' exact triples, where made
        self._xk = np.zeros(S, dtype=bool)
        fs = sid[es[fm]]
        self._xs[fs] = _tuples([t for t, k in zip(trips, fm.tolist()) if k])
        self._xk[fs] = True
        # the shapes decided by floats if every decision is proven: those of an eligible element
        fast_s = np.flatnonzero(eligible[first_element])
        fe = first_element[fast_s]
        self._La = np.full(S, np.nan)
        self._La[fast_s] = La[fe]
        # the float pipeline in blocks of shapes that stay in the cache (each shape's decisions are
        # its own: the values are those of one pass over all, at a third of the first touches)
        blocks = []
        for c0 in range(0, len(fe), _BLOCK):
            e = fe[c0:c0 + _BLOCK]
            blocks.append((c0, *_float_block(La[e], Lb[e], Lc[e], det[e], det_err[e], bins, bins_largest, thr)))
        del fl, Ls, La, Lb, Lc, det, det_err, same, sure, apart, r1, rep, is_first, sid, h, share  # (peak memory)
        ok = np.concatenate([bk[1] for bk in blocks]) if blocks else np.zeros(0, dtype=bool)
        # the slow shapes: everything not proven, on the exact integers
        fast_mask = np.zeros(S, dtype=bool)
        fast_mask[fast_s[ok]] = True
        slow_s = np.flatnonzero(~fast_mask)
        self._prefetch(slow_s)
        slow_shapes = self._xs[slow_s].tolist()
        base = MA._exact_base(slow_shapes, lambda k: ids[first_element[slow_s[k]]], bins, bins_largest)
        # merge: per shape
        self.S = S
        self.w = np.asarray(w, dtype=np.int64)
        Kall = np.zeros(S, dtype=np.int64)
        csall, Nall, caseall = (np.zeros(S, dtype=np.int64) for _ in range(3))
        self.n_float_shapes = int(ok.sum())  # the shapes decided by the floats alone
        for c0, okb, per_shape, _ in blocks:
            fk = fast_s[c0:c0 + len(okb)][okb]
            for dst, fv in zip((Kall, csall, Nall, caseall), per_shape):
                dst[fk] = fv[okb]
        for dst, sv in ((Kall, base.K), (csall, base.cs), (Nall, base.N), (caseall, base.case)):
            dst[slow_s] = sv
        self.K, self.cs, self.N, self.case = Kall, csall, Nall, caseall
        self.off = np.zeros(S + 1, dtype=np.int64)
        np.cumsum(Kall, out=self.off[1:])
        Ct = int(self.off[-1])
        # per class: the fast ones where their shape starts, the exact ones likewise
        # (every float row is written: those of shapes not proven to a slot past the classes, ``Ct``,
        # which the arrays drop; no row is gathered by a mask first)
        fpos = []
        for c0, okb, _, per_class in blocks:
            sh, jj = per_class[:2]
            fp = self.off[fast_s[c0 + sh]]
            fp += jj
            fp[~okb[sh]] = Ct
            fpos.append(fp)
            per_class[0] = per_class[1] = sh = jj = None  # (each block's arrays freed once placed: peak memory)
        ssh = slow_s[base.shape]
        spos = self.off[ssh] + base.j

        def classes(k, sv, dtype=np.int64):  # the blocks' float values ``k`` (see _float_block), the exact ``sv``
            out = np.empty(Ct + 1, dtype=dtype)
            for fp, bk in zip(fpos, blocks):
                out[fp] = bk[3][k]
                bk[3][k] = None  # (placed: freed)
            out[spos] = sv
            return out[:Ct]

        # (each shape's classes one after the other, K of them from off: its number and the
        # class's place in it from the sizes alone, sequential passes instead of two scatters)
        self.shape = np.repeat(np.arange(S, dtype=np.int64), Kall)
        self.j = np.arange(Ct, dtype=np.int64)
        self.j -= self.off[self.shape]
        r = classes(2, base.r)
        self.bs = classes(3, base.bs)
        self.bg = classes(4, base.bg)
        blw = classes(5, base.alpha < thr, bool)
        # what argmin_alpha needs: bounds of every class's angle, exact where known
        # (the float angle and its bound, 0 for an exact one: lo, hi = angle ∓ bound when asked)
        self._alpha_c = classes(6, base.alpha, np.float64)
        self._alpha_e = classes(7, 0.0, np.float64)
        self._alpha_known = np.full(Ct, np.nan)
        self._alpha_known[spos] = base.alpha
        # distinct classes: normalized triples, exact where two may be equal
        with np.errstate(all="ignore"):
            fr = classes(8, [q / p + _PHI * (w / p) for p, q, w in base.trip], np.float64)
            tol_ok = classes(9, True, bool)
            self._fr, self._fr_ok = fr, tol_ok & np.isfinite(fr) & (fr > 0)
            # the float longest edge of a float-decided class, and of its shape
            self._fa = classes(10, np.nan, np.float64)  # (both edges: a + φ·c, within the same bound)
        # (the float rows and per-shape float results are all placed: freed before the tables' rest)
        del fr, tol_ok, classes, fpos, spos, blocks, ok, base
        self._derive(r, blw, bins, bins_largest)
        del r, blw

    # ------------------------------------------------------------ exact, when asked
    def _prefetch(self, shapes) -> None:
        """Make the exact triples of ``shapes`` (from their first elements) where not made."""
        sh = np.asarray(shapes, dtype=np.int64)
        need = _uniq(sh[~self._xk[sh]])
        if len(need):
            self._xs[need] = _tuples(exact_triples(self._pts, self._tri, self.first_element[need]))
            self._xk[need] = True

    def _class_triples(self, cls) -> list:
        """The exact triples of classes ``cls`` (flat indices): ``f^j`` of their shape's triple, on
        object arrays as :func:`mesh_analysis._orbits` steps them."""
        cls = np.asarray(cls, dtype=np.int64)
        out: list = [None] * len(cls)
        sh = self.shape[cls]
        self._prefetch(sh)
        js = self.j[cls]
        if len(cls) <= _FEW_CLASSES:  # (one at a time: partition.f on Python integers, as f_arrays steps them)
            xs = self._xs
            for i, (s, jv) in enumerate(zip(sh.tolist(), js.tolist())):
                t = xs[s]
                for _ in range(jv):
                    t = _f(t)
                out[i] = t
            return out
        for jv in _uniq(js).tolist():
            sel = np.flatnonzero(js == jv)
            t0 = self._xs[sh[sel]].tolist()
            a, b, c = (MA._obj([t[i] for t in t0]) for i in range(3))
            for _ in range(jv):
                a, b, c = f_arrays(a, b, c)
            for i, t in zip(sel.tolist(), zip(a.tolist(), b.tolist(), c.tolist())):
                out[i] = t
        return out

    def _exact_alpha_of(self, cls: np.ndarray) -> np.ndarray:
        cls = np.asarray(cls, dtype=np.int64)
        out = self._alpha_known[cls].copy()
        miss = np.flatnonzero(np.isnan(out))
        if len(miss):
            km = cls[miss]
            trips = self._class_triples(km)
            t0 = self._xs[self.shape[km]].tolist()
            if len(km) <= _FEW_CLASSES:  # (one at a time: the floats of _atan2_deg, entry by entry)
                atan2 = exact._atan2_exact
                v = np.array([atan2(4 * a * b - (a + b - c) ** 2, p + q - w) for (a, b, c), (p, q, w) in zip(t0, trips)],
                             dtype=np.float64)
                v *= MA._RAD2DEG
                out[miss] = v
            else:
                dc = MA._obj([4 * a * b - (a + b - c) ** 2 for a, b, c in t0])
                key = MA._obj([a + b - c for a, b, c in trips])
                out[miss] = MA._atan2_deg(dc, key)
            self._alpha_known[km] = out[miss]
        return out

    def argmin_alpha(self, idx: np.ndarray) -> tuple[int, float]:
        if "alpha" in self.__dict__:
            return super().argmin_alpha(idx)
        idx = np.asarray(idx, dtype=np.int64)
        c, e = self._alpha_c[idx], self._alpha_e[idx]
        lo, hi = c - e, c + e
        cand = np.flatnonzero(lo <= hi.min())  # every class that may hold the smallest angle
        vals = self._exact_alpha_of(idx[cand])
        k = int(np.argmin(vals))
        return int(cand[k]), float(vals[k])

    def _may_meet(self, cl: np.ndarray, run: np.ndarray) -> np.ndarray:
        """Mask of the classes ``cl`` in runs ``run`` (-1: alone, always kept) where two classes
        may be equal.  Two first classes are two distinct shapes' triples; two second classes of
        shapes acute from the start are distinct too (``f(f(t)) = t`` for those: ``f`` is one to
        one there).  So a run of only first classes, or of only such second classes, is of
        distinct classes; any other run of two or more is compared."""
        j = self.j[cl]
        sh = self.shape[cl]
        kind = np.where(j == 0, 0, np.where((j == 1) & (self.N[sh] == 0) & (self.case[sh] == 3), 1, 2))
        alone = run < 0
        r = np.where(alone, 0, run)
        n = int(r.max()) + 1 if len(r) else 0
        has = [np.bincount(r[(kind == k) & ~alone], minlength=n) > 0 for k in range(3)]
        size = np.bincount(r[~alone], minlength=n)
        check = (size >= 2) & (has[2] | (has[0] & has[1]))
        return alone | check[r]

    def _class_hashes(self, cl: np.ndarray) -> np.ndarray:
        """Per class ``cl`` (flat indices), :func:`similarity_invariant` of its exact triple, or
        ``-1`` where not known (classes ``j >= 2``; a ``t_1`` whose shape's longest edge is not
        proven strictly longest by the floats; ``e1 ≡ 0``).  ``t_0`` is the shape's first element
        (its squared edges in any order), ``t_1 = f(t_0)`` the multiset ``{b, c, 2(b+c) - a}`` with
        ``a`` the longest (which of the two when the longest are tied does not matter)."""
        cl = np.asarray(cl, dtype=np.int64)
        out = np.full(len(cl), -1, dtype=np.int64)
        j = self.j[cl]
        sel = np.flatnonzero(j <= 1)
        if not len(sel):
            return out
        e = self.first_element[self.shape[cl[sel]]]
        ue, inv = np.unique(e, return_inverse=True)
        sub_pts, sub_tri = _submesh(self._pts, self._tri[ue])
        kx = _residues(np.concatenate([sub_pts[:, 0], sub_pts[:, 1]]))  # (one grid per element does)
        X, Y = kx[: len(sub_pts)], kx[len(sub_pts):]
        px, py = sub_pts[:, 0], sub_pts[:, 1]
        R, F = [], []
        safe = np.ones(len(ue), dtype=bool)
        for p, q in ((sub_tri[:, 1], sub_tri[:, 2]), (sub_tri[:, 0], sub_tri[:, 2]), (sub_tri[:, 0], sub_tri[:, 1])):
            dx, dy = _modp(X[q] - X[p] + _P), _modp(Y[q] - Y[p] + _P)
            R.append(_modp(dx * dx + dy * dy))
            with np.errstate(all="ignore"):
                fx, fy = px[q] - px[p], py[q] - py[p]
                for v in (fx, fy):
                    av = np.abs(v)
                    safe &= (av == 0) | ((av >= MA._SAFE_LO) & (av <= MA._SAFE_HI))
                F.append(fx * fx + fy * fy)
        R, F = np.stack(R, axis=1), np.stack(F, axis=1)
        m = np.argmax(F, axis=1)  # the longest edge, where proven strictly longest
        rows = np.arange(len(ue))
        top = F[rows, m]
        F2 = F.copy()
        F2[rows, m] = -np.inf
        with np.errstate(all="ignore"):
            strict = safe & (top - F2.max(axis=1) > MA._LEN_REL * top)
        a = R[rows, m]
        bc = _modp(R.sum(axis=1) - a)  # b + c
        R1 = R.copy()
        R1[rows, m] = _modp(2 * bc - a + _P)
        both = np.concatenate([R, R1])  # (t_0 and t_1 in one call: one inversion tree)
        h = similarity_invariant(both[:, 0], both[:, 1], both[:, 2])
        h0, h1 = h[:len(ue)], np.where(strict, h[len(ue):], -1)
        out[sel] = np.where(j[sel] == 0, h0[inv], h1[inv])
        return out

    def _may_be_similar(self, cl: np.ndarray, run: np.ndarray) -> np.ndarray:
        """Mask of the classes ``cl`` (in runs ``run``, -1: alone) that may be similar to another
        of them: all but those whose :meth:`_class_hashes` value is known and no other's, in a
        run of only known values (and none at all if an alone class's value is not known)."""
        h = self._class_hashes(cl)
        unknown = h < 0
        keep = np.ones(len(cl), dtype=bool)
        if (unknown & (run < 0)).any():
            return keep
        r = np.where(run < 0, 0, run)
        n = int(r.max()) + 1
        bad_run = np.bincount(r[unknown & (run >= 0)], minlength=n) > 0
        known = np.flatnonzero(~unknown)
        hs = h[known]
        o = np.argsort(hs, kind="stable")
        s = hs[o]
        dup = np.zeros(len(s), dtype=bool)
        eq = s[1:] == s[:-1]
        dup[1:] |= eq
        dup[:-1] |= eq
        single = np.zeros(len(cl), dtype=bool)
        single[known[o[~dup]]] = True
        keep[single & np.where(run < 0, not unknown.any(), ~bad_run[r])] = False
        return keep

    def _same_size(self, cl: np.ndarray, run: np.ndarray) -> np.ndarray:
        """Mask of the classes ``cl`` (in runs ``run`` of similar ones, -1: none) whose exact
        ``a + φ·c`` may equal another's of its run: from the float class's scaled by its shape's
        exact longest edge (within ``_TOL_R/2 + 2^-48`` relative), exact for the others."""
        sh = self.shape[cl]
        self._prefetch(sh)
        fa = self._fa[cl]
        mag = np.full(len(cl), np.inf)
        fl = np.flatnonzero(~np.isnan(fa))
        if len(fl):
            a0 = np.array([t[0] for t in self._xs[sh[fl]].tolist()], dtype=object)
            try:
                a0f = a0.astype(np.float64)
            except OverflowError:
                a0f = np.full(len(fl), np.inf)
            with np.errstate(all="ignore"):
                mag[fl] = fa[fl] * (a0f / self._La[sh[fl]])
        ex = np.flatnonzero(np.isnan(fa))
        if len(ex):
            big = self._class_triples(cl[ex])
            mag[ex] = [float(a) + _PHI * float(c) if a.bit_length() < 1000 else math.inf for a, _, c in big]
        out = ~np.isfinite(mag) | (run < 0)
        o = np.lexsort((mag, run))
        ms, rs = mag[o], run[o]
        with np.errstate(invalid="ignore"):  # (inf - inf: those are kept anyway)
            near = (rs[1:] == rs[:-1]) & ((ms[1:] - ms[:-1]) <= 4 * _TOL_R * ms[1:])
        out[o[1:][near]] = True
        out[o[:-1][near]] = True
        return out

    def exact_shapes(self) -> list:
        """Every shape's reduced triple, numbered as first seen."""
        self._prefetch(np.arange(self.S))
        return self._xs.tolist()

    @property
    def _exact(self) -> MA._Tables:
        ex = self.__dict__.get("_exact_tables")
        if ex is None:
            bins, bins_largest, thr = self._bins_args
            ex = MA._Tables(self.exact_shapes(), self.w, self.first_element, self._ids, bins, bins_largest, thr)
            if not (np.array_equal(ex.K, self.K) and np.array_equal(ex.bs, self.bs) and np.array_equal(ex.bg, self.bg)
                    and np.array_equal(ex.below, self.below) and np.array_equal(ex.jmin, self.jmin)):
                raise AssertionError("the float-decided report differs from the exact one")  # pragma: no cover
            self.__dict__["_exact_tables"] = ex
        return ex

    @property
    def alpha(self) -> np.ndarray:
        a = self.__dict__.get("alpha")
        if a is None:
            a = self.__dict__["alpha"] = self._exact.alpha
        return a

    @property
    def A_sum(self) -> np.ndarray:
        return self._exact.A_sum

    @property
    def trip(self) -> list:
        return self._exact.trip

    @property
    def uid(self) -> np.ndarray:
        u = self.__dict__.get("_uid")
        if u is not None:
            return u
        Ct = len(self.shape)
        fr = self._fr
        loose = np.flatnonzero(~self._fr_ok)  # floats too loose: the key from the integers
        if len(loose):
            fr = fr.copy()
            fr[loose] = [q / p + _PHI * (v / p) for p, q, v in self._class_triples(loose)]
        with np.errstate(invalid="ignore"):
            fine = np.isfinite(fr) & (fr > 0)
        if fine.all():  # (nearly always: no class left out of the runs)
            del fine
            cand, runs = _close_runs(fr, runs=True)
        else:
            cand = ~fine
            ok = np.flatnonzero(fine)
            close, run = _close_runs(fr[ok], runs=True)
            runs = np.full(Ct, -1, dtype=np.int64)
            runs[ok] = run
            cand[ok[close]] = True
            del ok, close, run, fine
        cl = np.flatnonzero(cand)
        del cand
        if len(cl):  # runs where two classes may be equal (see _may_meet), then of equal size
            cl = cl[self._may_meet(cl, runs[cl])]
        # (a class not similar to any other of the candidates: distinct; a few candidates are compared
        # by their exact triples at once, below: every class equal to another is among them)
        if len(cl) > _FEW_CLASSES:
            cl = cl[self._may_be_similar(cl, runs[cl])]
        if len(cl) > _FEW_CLASSES:
            cl = cl[self._same_size(cl, runs[cl])]
        rep = np.arange(Ct, dtype=np.int64)
        if len(cl):
            first: dict = {}
            rep[cl] = [first.setdefault(t, k) for t, k in zip(self._class_triples(cl), cl.tolist())]
        is_first = rep == np.arange(Ct)
        u = (np.cumsum(is_first) - 1)[rep]
        self.__dict__["_uid"] = u
        return u


def applies(mesh) -> bool:
    """Whether the mesh's triples are those of its float points (read from a file or arrays, not a
    refinement's exact grid, nor set by hand): then :class:`FastTables` decides from the floats."""
    return bool(getattr(mesh, "__dict__", {}).get("_triples_from_points", False))


class _Lazy:
    def __repr__(self):
        return "<made when first read>"

    def __reduce__(self):  # pickled and copied as the one marker (a mesh sent to a worker process)
        return "_LAZY"


#: TriMesh.triples not made yet (:mod:`fourtle.io.mesh_read`)
_LAZY = _Lazy()
