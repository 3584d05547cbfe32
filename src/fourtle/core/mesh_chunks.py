"""The mesh report by chunks of elements, in one process or split over processes (issue 20 item 5).

:func:`analyze_chunked` cuts a mesh's element arrays into chunks of ``chunk_elements`` elements,
gives each chunk (its own points and triangles, element numbers of the file) to
:func:`~fourtle.core.mesh_analysis.analyze_mesh`, and merges the per-chunk reports into one
:class:`ChunkedReport` whose ``to_json()`` is the text of the one-shot ``analyze_mesh(mesh).to_json()``,
character for character (the tests check it on the sample meshes and on random Triangle and gmsh
meshes cut unevenly, down to one element per chunk).

What merges, and how (everything exact):

* counts (elements, ``K`` distribution, histograms at level 0 and ``m``, the triangles below the
  threshold, the limit's shares over ``2n``): sums of exact integers, the fractions made at the end;
* the worst smallest angles: the smallest float (a class's angle is a function of its exact triple:
  the same in every chunk), a tie to the earlier chunk — the one-shot report names the first element
  (in the file's order) holding the worst shape, and so does this;
* the degrading elements: the chunks' lists one after the other (chunks are in the file's order), and the
  JSON's text of them joined from each chunk's part, written in its worker;
* the distinct shapes, the distinct classes ever, at the level and in the limit: a float-decided chunk
  (a mesh read from float points: :mod:`.mesh_fast`) sends its distinct classes as float keys (``b/a + φ·c/a``,
  each within a proven bound of the exact value), with flags and the element whose shape's ``f^j`` each is;
  the merge sorts all keys once (split over the forked workers by key ranges cut in gaps, above
  :data:`_SORT_SPLIT` keys) and compares exactly only classes of different chunks whose keys the bounds cannot
  part AND whose similarity hashes modulo a prime (of the exact triples, :func:`class_hashes`, made on the
  forked workers) are equal or not made: their exact triples are made in the reading process from the mesh's
  points.  At 1 M elements (Triangle, the unit square, chunks of 83 k): 2.0 M keys, 104 k hashed, ~400
  compared exactly.  A chunk with exact triples given (a refinement's) sends its classes as rows of 64-bit
  limbs of the exact integers, sorted by a hash and compared limb by limb.

Where the chunks run: in this process (``workers=1``), in ``workers`` processes of
:class:`concurrent.futures.ProcessPoolExecutor` (forked from the reading process where it runs no other
thread: each worker inherits the mesh's arrays and the reader's first floats (:func:`checked_chunk`: a chunk
of a checked mesh is not checked again) and is sent two numbers per chunk; else ``forkserver``: clean workers
that import fourtle once, sent each chunk's points and triangles), or on Dask (``scheduler="local-dask"``: a
local ``dask.distributed`` cluster of ``workers`` processes, forked from the reading process as the pool's are
where it runs no other thread (Dask's ``multiprocessing-method`` ``fork``), else spawned and sent the chunks;
``scheduler="tcp://host:8786"``: an existing cluster; each chunk sent its points and triangles).  No Python
integer travels; a chunk returns its counts and its distinct classes.  At most ``2 × workers`` chunks are in
flight.

Memory (measured on Triangle meshes of the unit square, ``benchmarks/bench_parallel.py``, 1 M and 10 M
elements): the reading process peaks at :data:`BYTES_PER_MESH_ELEMENT` per element (the reader's peak; it
then holds the mesh's arrays and first floats, and the chunks' distinct classes, ~2 per element, 15 bytes
each); each forked worker holds :data:`BYTES_PER_CHUNK_ELEMENT` per element of its chunk of its own (its
resident size also counts the pages of the inherited mesh it reads: shared, not copied).  The one-shot report
peaks at ~650 bytes per element, in one process.  At 10 M elements: 2.4 GB in the reading process and
0.26 GB of its own in each worker, against 6.1 GB for the one-shot report.
"""

from __future__ import annotations

import logging
import math
import operator
import os
import resource
import threading
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from .errors import FourtleError, InvalidInputError
from . import mesh_analysis as MA
from .mesh_analysis import LARGEST_BINS, SMALLEST_BINS, MAX_MESH_LEVEL, analyze_mesh

# the chunk sizes and the memory per element, quoted by `fourtle analyze --help` (no numpy there)
from .limits import AUTO_CHUNK_ELEMENTS, BYTES_PER_CHUNK_ELEMENT, BYTES_PER_MESH_ELEMENT, DEFAULT_CHUNK_ELEMENTS  # noqa: E402,F401

#: the most worker processes one may ask for
MAX_WORKERS = 1024
#: seconds to wait for a Dask scheduler to answer
DASK_TIMEOUT_S = 10.0
#: run once in each worker process when it starts (``None``: nothing); ``benchmarks/bench_parallel.py`` sets
#: ``os.setsid``: with the kernel's autogroup scheduling (``/proc/sys/kernel/sched_autogroup_enabled``) the
#: processes of one session share one session's CPU time on a loaded machine, as if on one core
WORKER_INITIALIZER = None
#: the local Dask cluster of ``scheduler="local-dask"`` (``n_workers`` is ``workers``; its status page on
#: a free port, never one another user of the machine holds)
LOCAL_DASK = {"threads_per_worker": 1, "processes": True, "dashboard_address": ":0", "silence_logs": logging.ERROR}


def _grouped(n: int) -> str:
    return f"{n:,}".replace(",", " ")


# ------------------------------------------------------------------------------ one chunk
@dataclass
class ChunkPartial:
    """What one chunk sends back: its counts (exact integers), its worst elements, its degrading
    elements and its distinct classes (rows of limbs, flags: 1 a shape, 2 at the level, 4 in the limit)."""

    n: int
    K_distribution: dict = field(default_factory=dict)
    K_max: int = 0
    worst: dict = field(default_factory=dict)  # level_0/level_m/limit -> (deg, element, class)
    h0: list = field(default_factory=list)
    hm: list = field(default_factory=list)
    hl: list = field(default_factory=list)  # numerators over 2n
    g0: list = field(default_factory=list)
    gm: list = field(default_factory=list)
    below: tuple = (0, 0, 0)  # level 0 (over n), level m (over n 4^m), limit (over 2n)
    degrading: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    degrading_text: str | None = None  # their part of the JSON's list (made in the worker: DEGRADING_SEP)
    rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.uint64))  # (classes, 3·limbs)
    flags: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    # the float-decided report's distinct classes instead of ``rows`` (``fr is not None``): per class its
    # float key, whether the key is finite and positive, its flags, and where to make it exactly (the
    # chunk's element holding its shape first, and ``j``: the class is ``f^j`` of that element's shape)
    fr: np.ndarray | None = None
    fine: np.ndarray | None = None
    rep_element: np.ndarray | None = None  # element rows within the chunk
    rep_j: np.ndarray | None = None
    offset: int = 0  # the chunk's first element row in the mesh (set by the merge)
    pid: int = 0
    peak_rss: int = 0  # this process's peak resident size (bytes) when the chunk was done
    cpu_s: float = 0.0  # this process's CPU seconds (user + system) when the chunk was done
    private_bytes: int = 0  # this process's memory of its own (not shared with the reading process) then


def _peak_rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _private_bytes() -> int:
    """This process's private resident memory (Linux ``smaps_rollup``: pages not shared with another process,
    e.g. not the mesh a forked worker inherited and only reads); 0 where not known."""
    try:
        with open("/proc/self/smaps_rollup") as f:
            return sum(int(line.split()[1]) for line in f if line.startswith(("Private_Clean:", "Private_Dirty:"))) * 1024
    except (OSError, ValueError, IndexError):
        return 0


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _limbs(triples: list) -> np.ndarray:
    """Rows ``(len, 3·L)`` of uint64: each integer of each triple as ``L`` 64-bit limbs, most
    significant first (``L`` from the largest integer: the first of each sorted triple)."""
    if not triples:
        return np.zeros((0, 3), np.uint64)
    n = len(triples)
    bits = max(map(int.bit_length, map(operator.itemgetter(0), triples)))
    L = max(1, -(-bits // 64))
    out = np.empty((n, 3 * L), np.uint64)
    mask = (1 << 64) - 1
    for i in range(3):  # object arrays of Python ints: one numpy call per limb (no Python loop)
        col = np.fromiter(map(operator.itemgetter(i), triples), object, n)
        for k in range(L):
            s = 64 * (L - 1 - k)
            out[:, i * L + k] = ((col >> s) & mask if s else col & mask).astype(np.uint64)
    return out


def _classes(rep) -> tuple[np.ndarray, np.ndarray]:
    """The distinct classes of a report's orbits as limb rows and flags (1: a shape of the mesh,
    2: present at the report's level, 4: in a final cycle), from its public fields: the exact shapes,
    each shape's ``K`` and ending case (so its cycle start: ``K - 1`` for a fixed right class, else
    ``K - 2``), and the classes ``t_j = f^j(shape)`` stepped on object arrays of Python integers
    (:func:`fourtle.core.partition.f_arrays`, as the report's orbits are).  Class ``t_j`` is present
    at level ``m`` exactly when ``j <= m`` (``2^m C(m, j)`` triangles before the cycle, the cycle's
    classes from their index on), in the limit when ``j >=`` the cycle start.  The float-decided report
    makes no exact class table for this: only the shapes' exact triples."""
    from .partition import f_arrays

    shapes = rep.shapes
    S = len(shapes)
    es = np.asarray(rep.element_shape, dtype=np.int64)
    K = np.zeros(S, np.int64)
    case = np.zeros(S, np.int64)
    K[es] = rep.per_element("K")
    case[es] = rep.per_element("ending_case")
    cs = np.where(case == 2, K - 1, K - 2)
    m = rep.level
    cols = [np.fromiter(map(operator.itemgetter(i), shapes), object, S) for i in range(3)]
    idx = np.arange(S)
    parts, flags = [], []
    j = 0
    a, b, c = cols
    while len(idx):
        parts.append(list(zip(a.tolist(), b.tolist(), c.tolist())))
        f = np.full(len(idx), 2 if j <= m else 0, np.uint8)
        if j == 0:
            f |= 1
        f[cs[idx] <= j] |= 4
        flags.append(f)
        j += 1
        more = K[idx] > j
        idx, a, b, c = idx[more], a[more], b[more], c[more]
        if len(idx):
            a, b, c = f_arrays(a, b, c)
    keys = [t for p in parts for t in p]
    rows, f = distinct_rows(_limbs(keys), np.concatenate(flags))
    return rows, f


#: what :func:`float_classes` reads of :class:`fourtle.core.mesh_fast.FastTables` (owned by mesh_fast: a
#: rename there must break ``tests/core/test_mesh_chunks.py::test_fast_tables_attributes_the_merge_reads``)
FAST_TABLE_ATTRIBUTES = ("_fr", "_fr_ok", "_class_triples", "uid", "shape", "j", "cs", "first_element")
#: and of :mod:`fourtle.core.mesh_fast` itself (the same test)
FAST_MODULE_NAMES = ("FastTables", "_PHI", "_TOL_R", "_value_order", "exact_triples", "_residues", "similarity_invariant",
                     "_P")


def class_hashes(points, triangles, rows, js) -> np.ndarray:
    """Per class ``f^j(shape of element row)``, the similarity invariant of its EXACT triple modulo a prime
    (equal classes: equal values; ``-1``: not made).  Made for ``j = 0`` (the shape: the invariant is
    symmetric, no order needed) and ``j = 1`` (the longest squared edge by the floats where they prove it, else
    on the grid integers)
    (``f(a, b, c)`` is the multiset ``{b, c, 2(b + c) - a}``), from the residues of the grid integers of
    the points (:func:`fourtle.core.mesh_fast._residues`: a scale common to the points; the invariant
    does not depend on it)."""
    from .mesh_fast import _P, _residues, similarity_invariant

    rows = np.asarray(rows, dtype=np.int64)
    js = np.asarray(js, dtype=np.int64)
    h = np.full(len(rows), -1, dtype=np.int64)
    sel = np.flatnonzero(js <= 1)
    if not len(sel):
        return h
    pts = np.asarray(points, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)[rows[sel]]
    used, inv = np.unique(t.ravel(), return_inverse=True)
    t = inv.reshape(-1, 3)
    p = pts[used]
    kx = _residues(np.concatenate([p[:, 0], p[:, 1]]))
    X, Y = kx[: len(p)], kx[len(p):]
    R, F = [], []
    safe = np.ones(len(t), dtype=bool)
    with np.errstate(all="ignore"):
        for u, v in ((1, 2), (0, 2), (0, 1)):  # the edge opposite vertex 0, 1, 2
            iu, iv = t[:, u], t[:, v]
            dx, dy = (X[iv] - X[iu]) % _P, (Y[iv] - Y[iu]) % _P
            R.append((dx * dx % _P + dy * dy % _P) % _P)
            fx, fy = p[iv, 0] - p[iu, 0], p[iv, 1] - p[iu, 1]
            for d in (fx, fy):
                ad = np.abs(d)
                safe &= (ad == 0) | ((ad >= MA._SAFE_LO) & (ad <= MA._SAFE_HI))
            F.append(fx * fx + fy * fy)  # within 4u relative (safe range)
    R, F = np.stack(R, axis=1), np.stack(F, axis=1)
    one = js[sel] == 1
    z = np.flatnonzero(~one)
    h[sel[z]] = similarity_invariant(R[z, 0], R[z, 1], R[z, 2])  # j = 0: the shape's own (no order needed)
    o1 = np.flatnonzero(one)
    if not len(o1):
        return h
    R, F, t, safe = R[o1], F[o1], t[o1], safe[o1]
    top = np.argmax(F, axis=1)
    k = np.arange(len(t))
    Fs = np.sort(F, axis=1)
    longest = safe & (Fs[:, 2] - Fs[:, 1] > 2.0**-45 * Fs[:, 2])  # the longest edge proven

    def h_f(top):
        a = R[k, top]
        rest = R[k[:, None], (top[:, None] + np.array([1, 2])) % 3]
        b, c = rest[:, 0], rest[:, 1]
        return similarity_invariant(b, c, (2 * (b + c) - a) % _P)

    h1 = h_f(top)
    tie = np.flatnonzero(~longest)  # the longest edges too close for the floats: exactly (few)
    if len(tie):  # on the grid integers of their points (object arrays: few elements)
        tt = t[tie]
        u2, inv2 = np.unique(tt.ravel(), return_inverse=True)
        tt = inv2.reshape(-1, 3)
        g = MA._grid_objects(p[u2][:, :2])
        GX, GY = g[0::2], g[1::2]
        q = []
        for u, v in ((1, 2), (0, 2), (0, 1)):
            dx, dy = GX[tt[:, v]] - GX[tt[:, u]], GY[tt[:, v]] - GY[tt[:, u]]
            q.append(dx * dx + dy * dy)
        q0, q1, q2 = q
        ex_top = np.where((q0 >= q1) & (q0 >= q2), 0, np.where(q1 >= q2, 1, 2)).astype(np.int64)
        top = top.copy()
        top[tie] = ex_top  # (equal longest edges: either gives the class)
        h1[tie] = h_f(top)[tie]
        longest[tie] = True
    h[sel[o1]] = np.where(longest, h1, -1)
    return h




def float_classes(rep) -> tuple | None:
    """The distinct classes of a float-decided report (its tables a
    :class:`~fourtle.core.mesh_fast.FastTables`), without a Python integer for the classes floats tell
    apart: ``(fr, fine, flags, rep_element, rep_j)`` per distinct class of the chunk (its ``uid``),
    ``fr`` the normalized key ``b/a + φ·c/a`` of the FastTables (within ``_TOL_R/2`` relative of the exact
    value; from the integers where the floats are too loose, as ``FastTables.uid`` does), ``fine`` whether
    it is finite and positive (else the merge compares the class exactly), the flags of :func:`_classes`
    and the chunk's element (row) whose shape's ``f^j`` the class is.  ``None``: not a float-decided report."""
    from . import mesh_fast

    t = rep._t
    if not isinstance(t, mesh_fast.FastTables):
        return None
    u = np.asarray(t.uid, dtype=np.int64)
    fr = np.array(t._fr, dtype=np.float64)
    loose = np.flatnonzero(~np.asarray(t._fr_ok, dtype=bool))
    if len(loose):
        fr[loose] = [q / p + mesh_fast._PHI * (v / p) for p, q, v in t._class_triples(loose)]
    n = len(u)
    U = int(u.max()) + 1 if n else 0
    first = np.full(U, n, dtype=np.int64)
    np.minimum.at(first, u, np.arange(n, dtype=np.int64))
    j = np.asarray(t.j, dtype=np.int64)
    cs = np.asarray(t.cs, dtype=np.int64)[t.shape]
    bits = (j == 0).view(np.uint8) | ((j <= rep.level).view(np.uint8) << 1) | ((j >= cs).view(np.uint8) << 2)
    flags = bits[first]  # (nearly every class of a chunk is its uid's only one: the others OR-ed in)
    dup = np.flatnonzero(first[u] != np.arange(n))
    if len(dup):
        np.bitwise_or.at(flags, u[dup], bits[dup])
    fr = fr[first]
    with np.errstate(invalid="ignore"):
        fine = np.isfinite(fr) & (fr > 0)
    rows = np.asarray(t.first_element, dtype=np.int64)[t.shape[first]]  # (narrow: fewer bytes sent)
    small = np.int32 if len(t.first_element) < 2**31 else np.int64
    return fr, fine, flags, rows.astype(small), j[first].astype(np.int32)


def _numerator(x: Fraction, den: int) -> int:
    """``x · den`` (an integer: ``x`` was made as ``k / den``)."""
    v = x * den
    assert v.denominator == 1
    return v.numerator


#: the separator of the JSON's list of degrading elements (:func:`fourtle.core.mesh_analysis.report_json`'s)
DEGRADING_SEP = ",\n    "


def _degrading(rep) -> np.ndarray:
    """The report's degrading elements as an array (``MeshReport._degrading``: not its list of ints)."""
    f = getattr(rep, "_degrading", None)
    return np.asarray(f() if callable(f) else rep.degrading_elements, dtype=np.int64)


def partial_of_report(rep) -> ChunkPartial:
    """The :class:`ChunkPartial` of a :class:`~fourtle.core.mesh_analysis.MeshReport` (its public
    fields only)."""
    n = rep.n_elements
    total = n << (2 * rep.level)
    fb = rep.fraction_below
    h, g = rep.histogram, rep.histogram_largest
    fc = float_classes(rep)
    if fc is None:  # exact tables (a refinement's triples): the classes as limb rows
        rows, flags = _classes(rep)
        extra = {}
    else:
        fr, fine, flags, re_, rj = fc
        rows = np.zeros((0, 3), np.uint64)
        extra = dict(fr=fr, fine=fine, rep_element=re_, rep_j=rj)
    sa, ww = rep.smallest_angle_deg, rep.worst_where
    deg = _degrading(rep)
    return ChunkPartial(
        n=n, K_distribution=dict(rep.K_distribution), K_max=rep.K_max,
        worst={k: (sa[k], ww[k]["element"], ww[k]["class"]) for k in ("level_0", "level_m", "limit")},
        h0=list(h["level_0"]), hm=list(h["level_m"]),
        hl=[_numerator(Fraction(s), 2 * n) for s in h["limit_fraction_exact"]],
        g0=list(g["level_0"]), gm=list(g["level_m"]),
        below=(_numerator(fb["level_0"], n), _numerator(fb["level_m"], total), _numerator(fb["limit"], 2 * n)),
        degrading=deg, degrading_text=MA._join_ints(deg, DEGRADING_SEP) if len(deg) else "", rows=rows, flags=flags,
        **extra,
        pid=os.getpid(), peak_rss=_peak_rss(), cpu_s=_cpu_s(), private_bytes=_private_bytes())


@dataclass
class _Sub:
    """A chunk with exact triples given (a refinement's), as ``analyze_mesh`` reads a mesh."""

    points: np.ndarray
    triangles: np.ndarray
    element_ids: np.ndarray
    triples: list
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    path: str | None = None


def checked_chunk(points, triangles, ids, floats=None):
    """The :class:`~fourtle.io.mesh_read.TriMesh` of a chunk of a mesh ``read_mesh`` or ``from_arrays`` checked
    (its own points, renumbered; no duplicate, every point used, no degenerate element: as the whole mesh),
    made as :func:`~fourtle.io.mesh_read.from_arrays` makes it without checking it again: triples lazy, the
    report's first floats ``floats`` (the mesh's, sliced: :func:`fourtle.core.mesh_fast.element_floats` of
    each element depends on its three points only) or made here."""
    from ..io.mesh_read import TriMesh
    from .mesh_fast import _LAZY, element_floats

    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    sub = TriMesh(pts, tri, np.asarray(ids, dtype=np.int64), [], [], None, _LAZY)
    sub.__dict__["_floats"] = element_floats(pts, tri) if floats is None else floats
    return sub


def analyze_chunk(points, triangles, ids, level, threshold_deg, bins, bins_largest, triples=None, *,
                  checked=False, floats=None) -> ChunkPartial:
    """One chunk: ``points`` its own (renumbered) points, ``triangles`` into them, ``ids`` the
    elements' numbers in the file; ``triples`` the exact triples when the mesh's are not those of its
    float points (then ``analyze_mesh`` takes them), else the float-decided report of the chunk, checked
    as :func:`fourtle.io.mesh_read.from_arrays` checks a mesh, or (``checked``: a chunk of a checked mesh)
    not again (:func:`checked_chunk`, with the mesh's ``floats`` of the chunk if given)."""
    ids = np.asarray(ids, dtype=np.int64)
    if triples is not None:
        sub = _Sub(np.asarray(points, dtype=np.float64), np.asarray(triangles, dtype=np.int64), ids, list(triples))
    elif checked:
        sub = checked_chunk(points, triangles, ids, floats)
    else:
        from ..io.mesh_read import from_arrays

        sub = from_arrays(np.asarray(points, dtype=np.float64), np.asarray(triangles, dtype=np.int64))
        sub.element_ids = ids
    rep = analyze_mesh(sub, level, threshold_deg=threshold_deg, bins=bins, bins_largest=bins_largest)
    return partial_of_report(rep)


# ------------------------------------------------------------------------------ the merge
def _widen(rows: np.ndarray, limbs: int) -> np.ndarray:
    """Rows of ``L`` limbs per integer as rows of ``limbs`` limbs (zeros in front: the same numbers)."""
    L = rows.shape[1] // 3
    if L == limbs:
        return rows
    out = np.zeros((rows.shape[0], 3, limbs), np.uint64)
    out[:, :, limbs - L:] = rows.reshape(-1, 3, L)
    return out.reshape(-1, 3 * limbs)


_MIX = np.uint64(0x9E3779B97F4A7C15)


def _row_hash(rows: np.ndarray) -> np.ndarray:
    h = np.zeros(rows.shape[0], np.uint64)
    with np.errstate(over="ignore"):
        for k in range(rows.shape[1]):
            h = (h ^ rows[:, k]) * _MIX
            h ^= h >> np.uint64(29)
    return h


def distinct_rows(rows: np.ndarray, flags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows (exact: sorted by hash, then equal hashes compared limb by limb) and the
    OR of the flags of each."""
    if rows.shape[0] <= 1:
        return rows, flags
    h = _row_hash(rows)
    order = np.argsort(h, kind="stable")
    hs, rs, fs = h[order], rows[order], flags[order]
    same_h = hs[1:] == hs[:-1]
    same_r = (rs[1:] == rs[:-1]).all(axis=1)
    odd = np.flatnonzero(same_h & ~same_r)
    if len(odd):  # a hash shared by unequal rows (rare): those runs exactly, by Python tuples
        start = np.flatnonzero(np.r_[True, ~same_h])
        runs = np.unique(np.searchsorted(start, odd, side="right") - 1)
        bounds = np.r_[start, len(hs)]
        keep_r, keep_f = [], []
        taken = np.zeros(len(hs), bool)
        for r in runs.tolist():
            a, b = bounds[r], bounds[r + 1]
            seen: dict = {}
            for i in range(a, b):
                k = tuple(rs[i].tolist())
                seen[k] = seen.get(k, 0) | int(fs[i])
            keep_r += list(seen)
            keep_f += list(seen.values())
            taken[a:b] = True
        rest = ~taken
        r2, f2 = distinct_rows_sorted(hs[rest], rs[rest], fs[rest])
        extra = np.array(keep_r, np.uint64).reshape(-1, rows.shape[1])
        return np.concatenate([r2, extra]), np.concatenate([f2, np.array(keep_f, np.uint8)])
    return distinct_rows_sorted(hs, rs, fs, same_h & same_r)


def distinct_rows_sorted(hs, rs, fs, dup=None):
    """Rows sorted by hash where equal hashes mean equal rows: one row per run, flags OR-ed."""
    if dup is None:
        dup = (hs[1:] == hs[:-1])
    start = np.flatnonzero(np.r_[True, ~dup]) if len(hs) else np.zeros(0, np.int64)
    if not len(start):
        return rs, fs
    return rs[start], np.bitwise_or.reduceat(fs, start)


class _Classes:
    """The distinct classes seen so far, kept compacted (sorted and merged now and then)."""

    def __init__(self):
        self.limbs = 1
        self.done = (np.zeros((0, 3), np.uint64), np.zeros(0, np.uint8))
        self.pending: list = []
        self.n_pending = 0

    def add(self, rows: np.ndarray, flags: np.ndarray) -> None:
        if not len(rows):
            return
        self.limbs = max(self.limbs, rows.shape[1] // 3)
        self.pending.append((rows, flags))
        self.n_pending += len(rows)
        if self.n_pending > max(len(self.done[0]), 1 << 20):
            self._compact()

    def _compact(self) -> None:
        parts = [self.done] + self.pending
        rows = np.concatenate([_widen(r, self.limbs) for r, _ in parts])
        flags = np.concatenate([f for _, f in parts])
        self.pending, self.n_pending = [], 0
        self.done = distinct_rows(rows, flags)

    def counts(self) -> dict:
        self._compact()
        f = self.done[1]
        return {"ever": len(f), "shapes": int(np.count_nonzero(f & 1)), "level": int(np.count_nonzero(f & 2)),
                "limit": int(np.count_nonzero(f & 4))}

    @property
    def nbytes(self) -> int:
        return sum(r.nbytes + f.nbytes for r, f in [self.done] + self.pending)


def _close_groups(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The entries of ``r`` (finite, > 0) in :func:`fourtle.core.mesh_fast._close_runs`'s close runs (within
    ``4·_TOL_R`` relative of a neighbour in sorted order), in sorted order, and a run number for each
    (ascending: a run's entries one after the other; equal exact values, one run), from the same sort of
    values, without its run number for every entry."""
    from .mesh_fast import _TOL_R, _value_order

    n = len(r)
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    o = _value_order(r)
    rs = r[o]
    with np.errstate(invalid="ignore"):
        gap = (rs[1:] - rs[:-1]) <= 4 * _TOL_R * rs[1:]  # (sorted neighbours i, i + 1 close)
    del rs
    close = np.zeros(n, dtype=bool)
    close[1:] |= gap
    close[:-1] |= gap
    p = np.flatnonzero(close)
    new_run = np.ones(len(p), dtype=bool)
    new_run[1:] = ~((p[1:] == p[:-1] + 1) & gap[p[:-1]])
    return o[p], np.cumsum(new_run) - 1


#: fewer classes to hash than twice this: hashed in the reading process, not sent to the workers
_HASH_SPLIT = 20_000


def forked_class_hashes(rows, js) -> np.ndarray:
    """:func:`class_hashes` in a forked worker, on the mesh it inherited."""
    return class_hashes(_FORKED["points"], _FORKED["triangles"], rows, js)


class _FloatClasses:
    """The distinct classes of float-decided chunks: every chunk's distinct classes by their float keys;
    keys of classes of different chunks that the error bounds cannot tell apart (a run of keys within
    ``4·_TOL_R`` relative, as :func:`fourtle.core.mesh_fast._close_runs` makes them, holding classes of two
    chunks or more), and keys not finite, are compared on their exact triples, made here from the mesh's
    points (the reduced triple of the element the chunk named, then ``f^j``).  Classes of one chunk are
    distinct already (the chunk's ``uid``).

    The keys are sorted once, at the end (:func:`_close_groups`: a sort of values, not an argsort; sorting
    each chunk's keys in its worker cost the workers more than it saved here)."""

    def __init__(self, points, triangles):
        self.points, self.triangles = points, triangles
        self.engine = None  # forked workers to make the hashes in (else this process)
        self.parts: list = []  # per chunk: flags, element rows (the chunk's), j, keys, whether each key is fine
        self.row_offsets: list = []  # per chunk, its first element's row in the mesh
        self.n_classes = 0
        self.bits = np.zeros(3, dtype=np.int64)  # the classes with flag 1, 2, 4
        self.exact_compared = 0  # classes compared on their exact triples (for the benchmarks and tests)
        self.hashed = 0  # classes given a hash of their exact triple (class_hashes)

    def add(self, p: ChunkPartial, chunk: int) -> None:
        n = len(p.fr)
        if not n:
            return
        self.n_classes += n
        flags = np.asarray(p.flags, dtype=np.uint8)
        self.parts.append((flags, np.asarray(p.rep_element), np.asarray(p.rep_j), np.asarray(p.fr, dtype=np.float64),
                           np.asarray(p.fine, dtype=bool)))
        self.row_offsets.append(p.offset)
        for i, bit in enumerate((1, 2, 4)):
            self.bits[i] += np.count_nonzero(flags & bit)

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for part in self.parts for a in part)

    def hashes(self, rows: np.ndarray, js: np.ndarray) -> np.ndarray:
        """:func:`class_hashes` of the classes ``f^j(shape of element row)``: here, or split over the workers
        (``self.engine``: forked workers, which hold the mesh)."""
        eng = self.engine
        if eng is None or len(rows) < 2 * _HASH_SPLIT:
            return class_hashes(self.points, self.triangles, rows, js)
        parts = np.array_split(np.arange(len(rows)), eng.workers)
        futures = [eng.submit(forked_class_hashes, rows[q], js[q]) for q in parts]
        return np.concatenate([eng.result(f) for f in futures])

    def exact_class_triples(self, rows: np.ndarray, js: np.ndarray) -> list:
        """The exact triples ``f^j(shape of element row)``."""
        from .mesh_fast import exact_triples
        from .partition import f_arrays

        shapes = exact_triples(self.points, self.triangles, rows)
        out: list = [None] * len(rows)
        for jv in np.unique(js).tolist():
            sel = np.flatnonzero(js == jv)
            a, b, c = (MA._obj([shapes[i][k] for i in sel.tolist()]) for k in range(3))
            for _ in range(jv):
                a, b, c = f_arrays(a, b, c)
            for i, t in zip(sel.tolist(), zip(a.tolist(), b.tolist(), c.tolist())):
                out[i] = t
        return out

    def _gather(self, g: np.ndarray, *cols: int) -> list:
        """Columns ``cols`` of the parts (0 flags, 1 element rows in the mesh, 2 j) at the global class numbers
        ``g``, without concatenating the columns (only these classes are read)."""
        outs = [np.empty(len(g), dtype=np.uint8 if col == 0 else np.int64) for col in cols]
        if not len(g):
            return outs
        part = np.searchsorted(self.offsets, g, side="right") - 1
        o = np.argsort(part, kind="stable")
        bounds = np.searchsorted(part[o], np.arange(len(self.parts) + 1))
        for k in np.flatnonzero(np.diff(bounds)).tolist():
            sel = o[bounds[k]:bounds[k + 1]]
            local = g[sel] - self.offsets[k]
            for out, col in zip(outs, cols):
                out[sel] = self.parts[k][col][local]
        for out, col in zip(outs, cols):
            if col == 1:  # (element rows: the chunk's, plus its first element's row in the mesh)
                out += np.asarray(self.row_offsets, dtype=np.int64)[part]
        return outs

    def counts(self) -> dict:
        if not self.parts:
            return {"ever": 0, "shapes": 0, "level": 0, "limit": 0}
        sizes = np.array([len(part[0]) for part in self.parts], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(sizes)])
        all_fine = all(part[4].all() for part in self.parts)
        keys = np.concatenate([part[3] if all_fine else part[3][part[4]] for part in self.parts])
        ok = None if all_fine else np.flatnonzero(np.concatenate([part[4] for part in self.parts]))
        cands = [] if all_fine else [np.flatnonzero(~np.concatenate([part[4] for part in self.parts]))]
        c, rs = self.close_groups(keys)
        del keys
        if len(c):
            # runs of close keys holding classes of two chunks or more: where every class of the run has a
            # hash, classes of different hashes are distinct (equal classes, equal hashes) and only the
            # groups of one hash spanning two chunks are compared; a run with a class without one, all of it
            if ok is not None:
                c = ok[c]
            ch = np.searchsorted(self.offsets, c, side="right") - 1
            start = np.flatnonzero(np.r_[True, rs[1:] != rs[:-1]])
            lens = np.diff(np.r_[start, len(rs)])
            mixed = np.minimum.reduceat(ch, start) != np.maximum.reduceat(ch, start)
            mm = np.flatnonzero(np.repeat(mixed, lens))
            hc = np.full(len(c), -1, dtype=np.int64)
            hc[mm] = self.hashes(*self._gather(c[mm], 1, 2))  # (these only)
            self.hashed = len(mm)
            unhashed = np.minimum.reduceat(hc, start) < 0
            cands.append(c[np.repeat(mixed & unhashed, lens)])
            g = np.flatnonzero(np.repeat(mixed & ~unhashed, lens))
            if len(g):
                o2 = np.lexsort((hc[g], rs[g]))
                g = g[o2]
                gr, gh, gc = rs[g], hc[g], ch[g]
                st = np.flatnonzero(np.r_[True, (gr[1:] != gr[:-1]) | (gh[1:] != gh[:-1])])
                gm = np.minimum.reduceat(gc, st) != np.maximum.reduceat(gc, st)
                cands.append(c[g[np.repeat(gm, np.diff(np.r_[st, len(g)]))]])
        ci = np.unique(np.concatenate(cands)) if cands else np.zeros(0, dtype=np.int64)
        self.exact_compared = len(ci)
        self.js = np.concatenate([part[2] for part in self.parts])  # (for the tests)
        ex: dict = {}
        f_ci, r_ci, j_ci = self._gather(ci, 0, 1, 2)
        if len(ci):
            for t, f in zip(self.exact_class_triples(r_ci, j_ci), f_ci.tolist()):
                ex[t] = ex.get(t, 0) | f
        self.parts = []
        f_ex = np.fromiter(ex.values(), np.uint8, len(ex))
        out = {"ever": self.n_classes - len(ci) + len(ex)}
        for i, (name, bit) in enumerate((("shapes", 1), ("level", 2), ("limit", 4))):
            out[name] = int(self.bits[i]) - int(np.count_nonzero(f_ci & bit)) + int(np.count_nonzero(f_ex & bit))
        return out

    def close_groups(self, keys: np.ndarray):
        """:func:`_close_groups` of the keys: here, or split over the forked workers (``self.engine``) by key
        ranges cut where two sorted neighbours are far apart (no run crosses a cut)."""
        eng = self.engine
        if eng is None or len(keys) < _SORT_SPLIT or eng.workers < 2:
            return _close_groups(keys)
        cuts = _key_cuts(keys, eng.workers)
        if cuts is None:
            return _close_groups(keys)
        part = np.searchsorted(cuts, keys)  # (no key at a cut)
        futures = []
        idx = []
        for k in range(len(cuts) + 1):
            sel = np.flatnonzero(part == k)
            idx.append(sel)
            futures.append(eng.submit(_close_groups, keys[sel]))
        c_all, r_all, base = [], [], 0
        for sel, f in zip(idx, futures):  # (parts in ascending key order: their runs one after the other)
            c, r = eng.result(f)
            c_all.append(sel[c])
            r_all.append(r + base)
            base += int(r[-1]) + 1 if len(r) else 0
        return np.concatenate(c_all), np.concatenate(r_all)


#: more keys than this: their close runs found by the forked workers, split by key ranges
_SORT_SPLIT = 2_000_000


def _key_cuts(keys: np.ndarray, n: int):
    """``n - 1`` values that cut the keys into ``n`` ranges of about as many keys, each cut between two
    sorted neighbours farther apart than ``8·_TOL_R`` relative (no key within ``4·_TOL_R`` of it: no close
    run across it), near the quantiles of a sample; ``None`` where none is found (keys crowded: one range)."""
    from .mesh_fast import _TOL_R

    rng = np.random.default_rng(0)
    sample = np.sort(keys[rng.integers(0, len(keys), 4096)])
    cuts = []
    for q in range(1, n):
        i = len(sample) * q // n
        v = sample[i]
        for w in (1, 8, 64):  # (the keys about the quantile: ~2w/4096 of them; wider if they hold no gap)
            lo, hi = sample[max(i - w, 0)], sample[min(i + w, len(sample) - 1)]
            near = np.sort(keys[(keys >= lo) & (keys <= hi)])
            with np.errstate(invalid="ignore"):
                gaps = np.flatnonzero(near[1:] - near[:-1] > 8 * _TOL_R * near[1:])
            if len(gaps):
                break
        else:
            return None
        i = gaps[np.argmin(np.abs(near[gaps] - v))]
        cuts.append(0.5 * (near[i] + near[i + 1]))  # (strictly between: the gap is far wider than an ulp)
    cuts = np.array(cuts)
    return cuts if (np.diff(cuts) > 0).all() else None


class ChunkedReport:
    """The merged report of a mesh analysed by chunks: the fields of
    :class:`~fourtle.core.mesh_analysis.MeshReport` that its text and JSON reports read, and
    ``as_dict()`` / ``to_json()`` equal to the one-shot report's.  (The per-shape tables, CSV tables
    and other levels need the whole mesh in one report: ``analyze_mesh``.)"""

    def __init__(self, mesh, level, thr, bins, bins_largest, skipped):
        self.path = getattr(mesh, "path", None)
        self.notes = list(getattr(mesh, "notes", []))
        self.skipped = skipped
        self.level, self.threshold_deg = level, thr
        self._bins, self._bins_largest = list(bins), list(bins_largest)
        nb, ng = len(bins) - 1, len(bins_largest) - 1
        self.n_elements = 0
        self._K: Counter = Counter()
        self.K_max = 0
        self._worst: dict = {}
        self._h0, self._hm, self._hl = [0] * nb, [0] * nb, [0] * nb
        self._g0, self._gm = [0] * ng, [0] * ng
        self._below = [0, 0, 0]
        self._degrading: list = []
        self._deg_text: list | None = []  # the chunks' parts of the JSON's list (None: one did not send its own)
        self._classes = _Classes()
        self._float_classes = _FloatClasses(np.asarray(mesh.points, dtype=np.float64),
                                            np.asarray(mesh.triangles, dtype=np.int64))
        self._float = None  # whether the chunks are float-decided (all are, or none)
        self.chunks = 0
        self.workers: dict = {}  # pid -> peak resident bytes reported by that process
        self.workers_cpu: dict = {}  # pid -> CPU seconds of that process after its last chunk
        self.workers_private: dict = {}  # pid -> the most private memory (bytes) that process had after a chunk

    def add(self, p: ChunkPartial) -> None:
        """Merge the next chunk (chunks in the file's order of elements)."""
        self.chunks += 1
        self.workers[p.pid] = max(self.workers.get(p.pid, 0), p.peak_rss)
        self.workers_cpu[p.pid] = max(self.workers_cpu.get(p.pid, 0.0), p.cpu_s)
        self.workers_private[p.pid] = max(self.workers_private.get(p.pid, 0), p.private_bytes)
        if not p.n:
            return
        self.n_elements += p.n
        self._K.update(p.K_distribution)
        self.K_max = max(self.K_max, p.K_max)
        for k, v in p.worst.items():
            if k not in self._worst or v[0] < self._worst[k][0]:  # a tie: the earlier chunk
                self._worst[k] = v
        for acc, add in ((self._h0, p.h0), (self._hm, p.hm), (self._hl, p.hl), (self._g0, p.g0), (self._gm, p.gm)):
            for i, v in enumerate(add):
                acc[i] += v
        for i, v in enumerate(p.below):
            self._below[i] += v
        if len(p.degrading):
            self._degrading.append(p.degrading)
            self._deg_text = None if p.degrading_text is None or self._deg_text is None else self._deg_text
            if self._deg_text is not None:
                self._deg_text.append(p.degrading_text)
        isf = p.fr is not None
        if self._float is None:
            self._float = isf
        elif self._float != isf:  # pragma: no cover - one mesh, one path
            raise AssertionError("float-decided and exact chunks in one report")
        if isf:
            self._float_classes.add(p, self.chunks - 1)
        else:
            self._classes.add(p.rows, p.flags)

    def finish(self) -> "ChunkedReport":
        """The merged report (``self._float_classes.engine``: forked workers, still running, for the merge's
        hashes and its sort, if set)."""
        cl = self._float_classes if self._float else self._classes
        self.merge_bytes = cl.nbytes
        c = cl.counts()
        self.exact_compared = getattr(cl, "exact_compared", None)  # (the float merge's work, for tests)
        self.hashed = getattr(cl, "hashed", None)
        self.distinct_shapes, self.distinct_shapes_ever = c["shapes"], c["ever"]
        self.classes_at_level, self.limit_classes = c["level"], c["limit"]
        n = self.n_elements
        self.K_distribution = {k: self._K[k] for k in sorted(self._K)}
        self.smallest_angle_deg = {k: v[0] for k, v in self._worst.items()}
        self.worst_where = {k: {"element": int(v[1]), "class": int(v[2])} for k, v in self._worst.items()}
        hl = [Fraction(v, 2 * n) for v in self._hl]
        self.histogram = {"edges_deg": list(self._bins), "level_0": list(self._h0), "level_m": list(self._hm),
                          "limit_fraction": [float(x) for x in hl],
                          "limit_fraction_exact": [f"{x.numerator}/{x.denominator}" for x in hl]}
        self.histogram_largest = {"edges_deg": list(self._bins_largest), "level_0": list(self._g0),
                                  "level_m": list(self._gm)}
        b0, bm, bl = self._below
        self.fraction_below = {"level_0": Fraction(b0, n), "level_m": Fraction(bm, n << (2 * self.level)),
                               "limit": Fraction(bl, 2 * n)}
        self._deg = np.concatenate(self._degrading) if self._degrading else np.zeros(0, np.int64)
        del self._degrading
        return self

    @property
    def degrading_elements(self) -> list[int]:
        return self._deg.tolist()

    @property
    def shapes(self):
        """Only its length (the distinct shapes): the shapes themselves stay in the chunks."""
        return range(self.distinct_shapes)

    def as_dict(self) -> dict:
        return MA.report_dict(self, self.distinct_shapes, self.classes_at_level, self.limit_classes,
                              self.degrading_elements)

    def to_json(self) -> str:
        """The one-shot report's text (:func:`fourtle.core.mesh_analysis.report_json`; the list of degrading
        elements joined from the chunks' parts of it, each written in its worker)."""
        d = MA.report_dict(self, self.distinct_shapes, self.classes_at_level, self.limit_classes, MA._SPLICE)
        if self._deg_text is None or not len(self._deg):
            return MA.report_json(d, self._deg)
        inner = "[\n    " + DEGRADING_SEP.join(self._deg_text) + "\n  ]"
        return MA.report_json(d, []).replace('"degrading_elements": []', f'"degrading_elements": {inner}', 1)


# ------------------------------------------------------------------------------ the engines
def check_workers(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= MAX_WORKERS:
        raise InvalidInputError(f"The number of workers must be a whole number from 1 to {MAX_WORKERS:,}, "
                                f"got {workers!r}.")
    return int(workers)


def check_chunk_elements(k) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise InvalidInputError(f"The chunk size must be a whole number of elements, at least 1, got {k!r}.")
    return int(k)


class _Renumber:
    """The points a chunk uses and its triangles renumbered onto them (ascending: ``np.unique``'s order), by
    marks in two arrays of the mesh's points kept between chunks (no sort; the marks cleared after each)."""

    def __init__(self):
        self.used = np.zeros(0, dtype=bool)
        self.local = np.zeros(0, dtype=np.int64)

    def __call__(self, t: np.ndarray, P: int) -> tuple[np.ndarray, np.ndarray]:
        if len(self.used) < P:
            self.used = np.zeros(P, dtype=bool)
            self.local = np.zeros(P, dtype=np.int64)
        used = self.used
        used[t] = True
        idx = np.flatnonzero(used[:P])
        used[idx] = False
        self.local[idx] = np.arange(len(idx), dtype=np.int64)
        return idx, self.local[t]


class _PerThread(threading.local):
    """One :class:`_Renumber` per thread (its marks are state: two threads reporting at once keep their own)."""

    def __init__(self):
        self.renumber = _Renumber()


_per_thread = _PerThread()


def _renumber(t: np.ndarray, P: int):
    return _per_thread.renumber(t, P)


def _chunk_args(points, tri, ids, a, b, small=True):
    """Points, triangles and element numbers of the chunk of elements ``a … b-1`` (its own points;
    ``small``: the triangles as int32 where they fit, to be sent)."""
    used, t = _renumber(tri[a:b], len(points))
    if small and len(used) < 2**31:
        t = t.astype(np.int32)
    return np.ascontiguousarray(points[used]), t, ids[a:b]


def _floats_of(floats, a: int, b: int):
    """The mesh's first floats (``element_floats``) of the elements ``a … b-1``: read-only views."""
    if floats is None:
        return None

    def view(x):
        v = x[a:b]
        v.flags.writeable = False  # (shared by every chunk of this process: a write would be a bug, loudly)
        return v

    Ls, *rest = floats
    return (tuple(view(x) for x in Ls), *(view(x) for x in rest))


class _InProcess:
    def __init__(self):
        self.workers = 1

    def submit(self, fn, *args, **kw):
        return fn(*args, **kw)

    @staticmethod
    def result(fut):
        return fut

    def close(self):
        pass


#: the mesh's arrays a forked worker reads its chunks from (set in the parent before the workers fork:
#: each worker has them copy-on-write, nothing sent but the chunk's first and last element)
_FORKED: dict = {}


def _fork_ok() -> bool:
    """Whether the workers may be forked from this process (``fork`` exists, and this process runs no
    other Python thread: forking a threaded process may deadlock the child)."""
    import multiprocessing as mp
    import threading

    return "fork" in mp.get_all_start_methods() and threading.active_count() == 1


def analyze_range(arrays: dict, a: int, b: int, level, threshold_deg, bins, bins_largest) -> ChunkPartial:
    """:func:`analyze_chunk` of the elements ``a … b-1`` of the mesh whose arrays (points, triangles, ids,
    triples, floats) this process holds: this one's, or the reading process's a forked worker inherited."""
    points, tri, ids, triples, floats = (arrays.get(k) for k in ("points", "triangles", "ids", "triples", "floats"))
    args = _chunk_args(points, tri, ids, a, b, False)
    if triples is not None:
        return analyze_chunk(*args, level, threshold_deg, bins, bins_largest, triples[a:b])
    return analyze_chunk(*args, level, threshold_deg, bins, bins_largest, checked=True, floats=_floats_of(floats, a, b))


def analyze_forked_range(a: int, b: int, level, threshold_deg, bins, bins_largest) -> ChunkPartial:
    """:func:`analyze_range` of the mesh this forked worker inherited."""
    return analyze_range(_FORKED, a, b, level, threshold_deg, bins, bins_largest)


class _Pool:
    """``workers`` processes of :class:`concurrent.futures.ProcessPoolExecutor`: forked from this process
    when it can (:func:`_fork_ok`: no start-up, the mesh inherited, each chunk sent as two numbers), else
    ``forkserver`` (clean workers that import fourtle once; each chunk sends its points and triangles)."""

    def __init__(self, workers: int, mesh_arrays: dict | None = None):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.forked = mesh_arrays is not None and _fork_ok()
        if self.forked:
            from ..io import mesh_read  # noqa: F401  (imported once here, not in each worker)
            from . import mesh_fast, partition  # noqa: F401

            _FORKED.clear()
            _FORKED.update(mesh_arrays)
            ctx = mp.get_context("fork")
        else:
            try:
                ctx = mp.get_context("forkserver")
                ctx.set_forkserver_preload(["fourtle.core.mesh_chunks"])
            except ValueError:  # pragma: no cover - no forkserver on this platform
                ctx = mp.get_context("spawn")
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=WORKER_INITIALIZER)
        self.workers = workers

    def submit(self, fn, *args, **kw):
        return self.pool.submit(fn, *args, **kw)

    @staticmethod
    def result(fut):
        return fut.result()

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)
        if self.forked:
            _FORKED.clear()


def import_distributed():
    """``dask.distributed``, or a sentence saying it is missing."""
    try:
        import dask.distributed as dd
    except ImportError:
        raise InvalidInputError("Dask is not installed: --scheduler needs it (pip install 'fourtle[dask]'); "
                                "--workers N splits the report over N processes without it.") from None
    return dd


def _check_reachable(address: str) -> None:
    """A quick TCP connection to ``tcp://host:port`` (so an address where nothing listens is said at once)."""
    import socket
    from urllib.parse import urlsplit

    u = urlsplit(address if "://" in address else f"tcp://{address}")
    if u.scheme not in ("tcp", "tls"):
        raise InvalidInputError(f"The Dask scheduler address {address!r} is not tcp://host:port (or local-dask).")
    try:
        host, port = u.hostname, u.port
    except ValueError:
        port = None
    if not host or port is None:
        raise InvalidInputError(f"The Dask scheduler address {address!r} is not tcp://host:port (or local-dask).")
    try:
        with socket.create_connection((host, port), timeout=DASK_TIMEOUT_S):
            pass
    except OSError as e:
        raise InvalidInputError(f"No Dask scheduler answers at {address}: {e.strerror or e}. Start one there "
                                "(`dask scheduler`, then `dask worker ADDRESS` on each machine) or use "
                                "--scheduler local-dask.") from None


class _Dask:
    """A ``dask.distributed`` client: a local cluster of ``workers`` processes, or an existing one."""

    def __init__(self, scheduler: str, workers: int, mesh_arrays: dict | None = None):
        dd = import_distributed()
        self.cluster = None
        self.forked = False
        if scheduler == "local-dask":
            self.forked = mesh_arrays is not None and _fork_ok()
            if self.forked:  # the workers forked from this process: no start-up of a fresh Python, the mesh inherited
                import dask

                _FORKED.clear()
                _FORKED.update(mesh_arrays)
                with dask.config.set({"distributed.worker.multiprocessing-method": "fork"}):
                    self.cluster = dd.LocalCluster(n_workers=workers, **LOCAL_DASK)
            else:
                self.cluster = dd.LocalCluster(n_workers=workers, **LOCAL_DASK)
            self.client = dd.Client(self.cluster)
        else:
            _check_reachable(scheduler)
            try:
                self.client = dd.Client(scheduler, timeout=DASK_TIMEOUT_S)
            except (OSError, TimeoutError) as e:
                raise InvalidInputError(f"The Dask scheduler at {scheduler} did not answer: {e}.") from None
        if WORKER_INITIALIZER is not None and self.cluster is not None:
            self.client.run(WORKER_INITIALIZER)
        n = len(self.client.scheduler_info().get("workers", {}))
        self.workers = max(n, workers if self.cluster else 1)

    def submit(self, fn, *args, **kw):
        return self.client.submit(fn, *args, pure=False, **kw)

    @staticmethod
    def result(fut):
        return fut.result()

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self.forked:
            _FORKED.clear()


def engine(workers: int = 1, scheduler: str | None = None, mesh_arrays: dict | None = None):
    """Where the chunks run (see :func:`analyze_chunked`); ``mesh_arrays`` (points, triangles, ids,
    triples) for processes forked from this one."""
    workers = check_workers(workers)
    if scheduler is not None:
        return _Dask(scheduler, workers, mesh_arrays)
    return _Pool(workers, mesh_arrays) if workers > 1 else _InProcess()


def default_chunk(T: int, workers: int = 1, scheduler: str | None = None) -> int:
    """Elements per chunk when not given: :data:`DEFAULT_CHUNK_ELEMENTS`, or fewer so that several
    workers get ~4 chunks each (not under 10,000 elements: a chunk costs ~13 ms besides its elements), the
    number of chunks a multiple of the workers where that keeps them at 10,000 elements or more."""
    if workers == 1 and scheduler is None:
        return DEFAULT_CHUNK_ELEMENTS
    k = max(1, min(DEFAULT_CHUNK_ELEMENTS, max(-(-T // (4 * workers)), 10_000)))
    n = -(-T // k)
    n = -(-n // workers) * workers  # a multiple of the workers: no worker idle in the last round
    k2 = -(-T // n)
    return k2 if k2 >= 10_000 else k


def analyze_chunked(mesh, level: int = 0, *, threshold_deg: float = 20.0, chunk_elements: int | None = None,
                    workers: int = 1, scheduler: str | None = None, bins=SMALLEST_BINS, bins_largest=LARGEST_BINS):
    """The report of ``mesh`` (a :class:`~fourtle.io.mesh_read.TriMesh`: read and checked) by chunks of
    ``chunk_elements`` elements (default :func:`default_chunk`), run in this process (``workers=1``), in
    ``workers`` processes, or on Dask (``scheduler``: ``"local-dask"`` or ``"tcp://host:port"``).

    A mesh read from float points sends each chunk its points and triangles (each chunk reads its own
    floats and integers); a mesh whose exact triples are not its points' (a refinement's) sends the
    chunk's triples too.  One chunk in this process is ``analyze_mesh(mesh)`` itself (a
    :class:`~fourtle.core.mesh_analysis.MeshReport`); several give a :class:`ChunkedReport` with the
    same JSON."""
    from . import mesh_fast
    from .limits import check_level

    m = check_level(level, "The level", MAX_MESH_LEVEL)
    thr = float(threshold_deg)
    if not (0.0 <= thr <= 180.0):
        raise FourtleError(f"The threshold angle {threshold_deg!r} is not between 0 and 180 degrees.")
    workers = check_workers(workers)
    T = int(np.asarray(mesh.triangles).shape[0])
    k = check_chunk_elements(default_chunk(T, workers, scheduler) if chunk_elements is None else chunk_elements)
    bins, bins_largest = tuple(bins), tuple(bins_largest)
    if k >= T and workers == 1 and scheduler is None:
        return analyze_mesh(mesh, m, threshold_deg=thr, bins=bins, bins_largest=bins_largest)
    points = np.asarray(mesh.points, dtype=np.float64)
    tri = np.asarray(mesh.triangles, dtype=np.int64)
    ids = np.asarray(mesh.element_ids, dtype=np.int64)
    triples = None if mesh_fast.applies(mesh) else mesh.triples
    # the reader's first floats of every element (read_mesh / from_arrays of a mesh without degenerate elements)
    floats = getattr(mesh, "__dict__", {}).get("_floats") if triples is None else None
    arrays = {"points": points, "triangles": tri, "ids": ids, "triples": triples, "floats": floats}
    eng = engine(workers, scheduler, arrays)
    forked = getattr(eng, "forked", False)
    here = isinstance(eng, _InProcess)
    merged = ChunkedReport(mesh, m, thr, bins, bins_largest, list(getattr(mesh, "skipped", [])))
    try:
        window = 2 * max(1, eng.workers)
        starts = list(range(0, T, k))
        futures: dict = {}
        nxt = 0
        for i in range(len(starts)):
            while nxt < len(starts) and nxt < i + window:
                a = starts[nxt]
                b = min(a + k, T)
                if forked:  # the worker has the mesh: two numbers sent
                    futures[nxt] = eng.submit(analyze_forked_range, a, b, m, thr, bins, bins_largest)
                elif here:
                    futures[nxt] = eng.submit(analyze_range, arrays, a, b, m, thr, bins, bins_largest)
                elif triples is not None:
                    futures[nxt] = eng.submit(analyze_chunk, *_chunk_args(points, tri, ids, a, b), m, thr, bins,
                                              bins_largest, triples[a:b])
                else:  # (its floats made there: fewer bytes sent)
                    futures[nxt] = eng.submit(analyze_chunk, *_chunk_args(points, tri, ids, a, b), m, thr, bins,
                                              bins_largest, checked=True)
                nxt += 1
            part = eng.result(futures.pop(i))
            part.offset = starts[i]
            merged.add(part)
        merged._float_classes.engine = eng if forked else None  # (the merge's hashes and sort on the workers)
        merged.finish()
    finally:
        merged._float_classes.engine = None
        eng.close()
    return merged


# ------------------------------------------------------------------------------ reading
def read_mesh_arrays(path, *, skip_degenerate: bool = False):
    """:func:`fourtle.io.mesh_read.read_mesh` (which no longer makes the exact triples of the elements:
    the chunks make their own)."""
    from ..io.mesh_read import read_mesh

    return read_mesh(path, skip_degenerate=skip_degenerate)
