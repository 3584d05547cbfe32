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
* the degrading elements: the chunks' lists one after the other (chunks are in the file's order);
* the distinct shapes, the distinct classes ever, at the level and in the limit: each chunk sends its
  distinct classes as fixed-width rows of 64-bit limbs of the exact integers (and three flags), the
  merge sorts the rows by a hash and compares them limb by limb (equal hashes of unequal rows are
  told apart exactly, never counted as one).

Where the chunks run: in this process (``workers=1``), in ``workers`` processes of
:class:`concurrent.futures.ProcessPoolExecutor` (``forkserver`` start: clean workers that import
fourtle once), or on Dask (``scheduler="local-dask"``: a local ``dask.distributed`` cluster of
``workers`` processes; ``scheduler="tcp://host:8786"``: an existing cluster).  A chunk sends its
points and triangles (floats and point numbers), never Python integers; it returns its counts and
its distinct classes.  At most ``2 × workers`` chunks are in flight.

Memory (measured on Triangle meshes of the unit square, ``benchmarks/bench_parallel.py``): the reading
process peaks at :data:`BYTES_PER_MESH_ELEMENT` per element (the reader's peak; then it holds the mesh's
arrays, ~40 bytes per element, and the merged classes, ``24·⌈bits/64⌉ + 1`` bytes per distinct class, ~2
distinct classes per element for a random mesh); each worker at :data:`BYTES_PER_CHUNK_ELEMENT` per element
of its chunk.  The one-shot report peaks at ~1.2 KB per element, in one process.
"""

from __future__ import annotations

import json
import logging
import math
import operator
import os
import resource
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from .errors import FourtleError, InvalidInputError
from .mesh_analysis import LARGEST_BINS, SMALLEST_BINS, MAX_MESH_LEVEL, analyze_mesh

#: the default number of elements per chunk (a worker's working set ~4 KB per element: ~400 MB)
DEFAULT_CHUNK_ELEMENTS = 100_000
#: meshes of more elements are reported by chunks even with one worker: the one-shot report's peak is
#: ~1.2 KB per element (1 M elements: 1.16 GB, bench_parallel), ~14 GB here; by chunks the reading
#: process peaks at ~0.7 KB per element (the reader's own peak: meshio and the checks) and each worker at
#: ~4 KB per element of its chunk, but the chunks cost ~3 times the one-shot report's time (each chunk
#: makes its shapes' exact triples, which the one-shot float-decided report does not need)
AUTO_CHUNK_ELEMENTS = 12_000_000
#: the reading process's peak per element when the report goes by chunks (measured, 1 M elements)
BYTES_PER_MESH_ELEMENT = 720
#: a worker's peak resident size per element of its chunks (measured on Triangle meshes of the unit square,
#: 1 M elements in chunks of 125 k: 480-490 MB per worker after 4 chunks, its imports included)
BYTES_PER_CHUNK_ELEMENT = 4_000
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
    rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.uint64))  # (classes, 3·limbs)
    flags: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    pid: int = 0
    peak_rss: int = 0  # this process's peak resident size (bytes) when the chunk was done


def _peak_rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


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


def _numerator(x: Fraction, den: int) -> int:
    """``x · den`` (an integer: ``x`` was made as ``k / den``)."""
    v = x * den
    assert v.denominator == 1
    return v.numerator


def partial_of_report(rep) -> ChunkPartial:
    """The :class:`ChunkPartial` of a :class:`~fourtle.core.mesh_analysis.MeshReport` (its public
    fields only)."""
    n = rep.n_elements
    total = n << (2 * rep.level)
    fb = rep.fraction_below
    h, g = rep.histogram, rep.histogram_largest
    rows, flags = _classes(rep)
    sa, ww = rep.smallest_angle_deg, rep.worst_where
    return ChunkPartial(
        n=n, K_distribution=dict(rep.K_distribution), K_max=rep.K_max,
        worst={k: (sa[k], ww[k]["element"], ww[k]["class"]) for k in ("level_0", "level_m", "limit")},
        h0=list(h["level_0"]), hm=list(h["level_m"]),
        hl=[_numerator(Fraction(s), 2 * n) for s in h["limit_fraction_exact"]],
        g0=list(g["level_0"]), gm=list(g["level_m"]),
        below=(_numerator(fb["level_0"], n), _numerator(fb["level_m"], total), _numerator(fb["limit"], 2 * n)),
        degrading=np.asarray(rep.degrading_elements, dtype=np.int64), rows=rows, flags=flags,
        pid=os.getpid(), peak_rss=_peak_rss())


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


def analyze_chunk(points, triangles, ids, level, threshold_deg, bins, bins_largest, triples=None) -> ChunkPartial:
    """One chunk: ``points`` its own (renumbered) points, ``triangles`` into them, ``ids`` the
    elements' numbers in the file; ``triples`` the exact triples when the mesh's are not those of its
    float points (then ``analyze_mesh`` takes them), else the chunk is checked and read from its
    floats as :func:`fourtle.io.mesh_read.from_arrays` does (the float-decided report)."""
    ids = np.asarray(ids, dtype=np.int64)
    if triples is None:
        from ..io.mesh_read import from_arrays

        sub = from_arrays(np.asarray(points, dtype=np.float64), np.asarray(triangles, dtype=np.int64))
        sub.element_ids = ids
    else:
        sub = _Sub(np.asarray(points, dtype=np.float64), np.asarray(triangles, dtype=np.int64), ids, list(triples))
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


_SPLICE = "fourtle:degrading-elements"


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
        self._classes = _Classes()
        self.chunks = 0
        self.workers: dict = {}  # pid -> peak resident bytes reported by that process

    def add(self, p: ChunkPartial) -> None:
        """Merge the next chunk (chunks in the file's order of elements)."""
        self.chunks += 1
        self.workers[p.pid] = max(self.workers.get(p.pid, 0), p.peak_rss)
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
        self._classes.add(p.rows, p.flags)

    def finish(self) -> "ChunkedReport":
        c = self._classes.counts()
        self.distinct_shapes, self.distinct_shapes_ever = c["shapes"], c["ever"]
        self.classes_at_level, self.limit_classes = c["level"], c["limit"]
        self.merge_bytes = self._classes.nbytes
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
        return {
            "file": self.path,
            "elements": self.n_elements,
            "skipped": [{"element": e, "reason": r} for e, r in self.skipped],
            "notes": list(self.notes),
            "distinct_shapes": self.distinct_shapes,
            "distinct_shapes_ever": self.distinct_shapes_ever,
            "K_max": self.K_max,
            "K_distribution": {str(k): n for k, n in self.K_distribution.items()},
            "level": self.level,
            "triangles_at_level": self.n_elements * 4**self.level,
            "classes_at_level": self.classes_at_level,
            "smallest_angle_deg": dict(self.smallest_angle_deg),
            "worst_element": dict(self.worst_where),
            "threshold_deg": self.threshold_deg,
            "fraction_below_threshold": {k: float(v) for k, v in self.fraction_below.items()},
            "fraction_below_threshold_exact": {k: f"{v.numerator}/{v.denominator}"
                                               for k, v in self.fraction_below.items()},
            "degrading_elements": self.degrading_elements,
            "histogram": self.histogram,
            "histogram_largest": self.histogram_largest,
            "limit_classes": self.limit_classes,
        }

    def to_json(self) -> str:
        """``json.dumps(self.as_dict(), indent=2, ensure_ascii=False) + "\\n"`` (the degrading
        elements joined, not indented one by one by the encoder)."""
        d = self.as_dict()
        bad = d["degrading_elements"]
        d["degrading_elements"] = _SPLICE
        text = json.dumps(d, indent=2, ensure_ascii=False) + "\n"
        inner = "[\n    " + ",\n    ".join(map(str, bad)) + "\n  ]" if bad else "[]"
        return text.replace(f'"degrading_elements": "{_SPLICE}"', f'"degrading_elements": {inner}', 1)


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


def _chunk_args(points, tri, ids, a, b):
    """Points, triangles and element numbers of the chunk of elements ``a … b-1`` (its own points)."""
    t = tri[a:b]
    used, local = np.unique(t, return_inverse=True)
    t = local.reshape(-1, 3).astype(np.int32 if len(used) < 2**31 else np.int64)
    return np.ascontiguousarray(points[used]), t, ids[a:b]


class _InProcess:
    def __init__(self):
        self.workers = 1

    def submit(self, fn, *args):
        return fn(*args)

    @staticmethod
    def result(fut):
        return fut

    def close(self):
        pass


class _Pool:
    """``workers`` processes of :class:`concurrent.futures.ProcessPoolExecutor`."""

    def __init__(self, workers: int):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        try:
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload(["fourtle.core.mesh_chunks"])
        except ValueError:  # pragma: no cover - no forkserver on this platform
            ctx = mp.get_context("spawn")
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=WORKER_INITIALIZER)
        self.workers = workers

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    @staticmethod
    def result(fut):
        return fut.result()

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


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

    def __init__(self, scheduler: str, workers: int):
        dd = import_distributed()
        self.cluster = None
        if scheduler == "local-dask":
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

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    @staticmethod
    def result(fut):
        return fut.result()

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def engine(workers: int = 1, scheduler: str | None = None):
    """Where the chunks run (see :func:`analyze_chunked`)."""
    workers = check_workers(workers)
    if scheduler is not None:
        return _Dask(scheduler, workers)
    return _Pool(workers) if workers > 1 else _InProcess()


def default_chunk(T: int, workers: int = 1, scheduler: str | None = None) -> int:
    """Elements per chunk when not given: :data:`DEFAULT_CHUNK_ELEMENTS`, or fewer so that several
    workers get ~4 chunks each (not under 10,000 elements: a chunk costs ~13 ms besides its elements)."""
    if workers == 1 and scheduler is None:
        return DEFAULT_CHUNK_ELEMENTS
    return max(1, min(DEFAULT_CHUNK_ELEMENTS, max(-(-T // (4 * workers)), 10_000)))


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
    eng = engine(workers, scheduler)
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
                futures[nxt] = eng.submit(analyze_chunk, *_chunk_args(points, tri, ids, a, b), m, thr, bins,
                                          bins_largest, None if triples is None else triples[a:b])
                nxt += 1
            merged.add(eng.result(futures.pop(i)))
    finally:
        eng.close()
    return merged.finish()


# ------------------------------------------------------------------------------ reading
def read_mesh_arrays(path, *, skip_degenerate: bool = False):
    """:func:`fourtle.io.mesh_read.read_mesh` (which no longer makes the exact triples of the elements:
    the chunks make their own)."""
    from ..io.mesh_read import read_mesh

    return read_mesh(path, skip_degenerate=skip_degenerate)
