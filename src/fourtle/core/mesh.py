"""Uniform 4T-LE refinement of one triangle as an indexed mesh, vectorized with numpy.

Every vertex of the level-``L`` mesh is a midpoint of an edge one level up, so all vertices lie
on the regular grid of barycentric coordinates with denominator ``n = 2^L``; the mesh is
conforming and uses every grid point.  Point ``(i, j)`` is ``(1 - i/n - j/n)·v0 + (i/n)·v1 +
(j/n)·v2`` and has index ``r(i) + j`` (rows ``i`` in order, ``r(i) = i·(n+1) - i(i-1)/2``).

Faces are in role order ``(P, Q, X)``: ``PQ`` the longest edge, ``P`` also ending the
second-longest edge, ``X`` the apex.  A class-``j`` face with midpoints ``M`` of ``PQ``, ``A`` of
``PX``, ``B`` of ``QX`` has children ``(P, M, A)`` and ``(M, Q, B)`` (similar to it, roles kept)
and ``(M, X, A)``, ``(M, X, B)`` (class ``next(j)``, roles from that class's exact squared edges).
Faces are grouped by class; one level's class-``c`` segment is, for each parent class ``j`` in
order, the children ``(P, M, A)`` then ``(M, Q, B)`` of the whole class-``j`` segment (when
``c = j``), then the other two (when ``c = next(j)``).

The descent runs on arrays of linear grid ids ``i·2^(L+1) + j`` (a midpoint's id is the mean of
two ids) down to level ``L - 2``.  The last two levels are a fixed pattern per parent class: the
16 grandchildren of a face are triangles of its 15-point subgrid ``P + a·U + b·V``
(``U = (Q - P)/4``, ``V = (X - P)/4``, ``a, b >= 0``, ``a + b <= 4``), and where each
grandchild block goes follows from the class counts alone.  So the descent ends with the exact
point index of every subgrid point (``r`` is quadratic: second differences along ``a`` and ``b``
are constants per face, so each point is two additions from its neighbour) and sixteen block
copies per parent class, straight into the output; no lookup table, no index array of the size
of the mesh.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import exact, limits
from .errors import LevelTooLargeError
from .orbit import DEFAULT_MAX_CLASSES, Orbit, compute_orbit
from .triangle import Triangle

MAX_LEVEL = limits.MAX_MESH_LEVEL


@dataclass(frozen=True)
class Mesh:
    """An indexed triangle mesh: ``points (P, 2) float64``, ``faces (F, 3) int32`` in role order
    ``(P, Q, X)``, ``labels (F,) int32`` the class index of each face."""

    points: np.ndarray
    faces: np.ndarray
    labels: np.ndarray
    level: int

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def nbytes(self) -> int:
        return int(self.points.nbytes + self.faces.nbytes + self.labels.nbytes)

    def _repr_png_(self) -> bytes:
        """The picture a notebook shows: the faces in their class colours (outlined when they fit)."""
        from .png import class_colors, mesh_picture

        return mesh_picture(self.points, self.faces, class_colors(self.labels))

    def _repr_html_(self) -> str:
        from .png import html_figure

        return html_figure(self._repr_png_(), f"level {self.level}: {self.n_faces:,} triangles, "
                           f"{self.points.shape[0]:,} points, in the colours of their classes", "mesh")


def estimate_bytes(level: int) -> int:
    """Peak memory that :func:`refine` needs at ``level``: an upper estimate, measured
    (:data:`limits.MESH_BYTES_PER_FACE` bytes per final face)."""
    return limits.MESH_BYTES_PER_FACE * 4**level


def memory_limit() -> int:
    """The fixed memory budget of a refined mesh (:func:`limits.mesh_memory_budget`): a fraction
    of the physical memory, not of the momentarily free memory, so a level passes or fails the
    same way every time on one machine."""
    return limits.mesh_memory_budget()


def check_level(level, max_bytes: int | None = None) -> int:
    """``level`` if :func:`refine` may build it, else a clear error; no work for any size."""
    level = limits.check_level(level, "The mesh level", limits.MAX_MESH_LEVEL)
    limit = memory_limit() if max_bytes is None else limits.check_int(max_bytes, "max_bytes", 0, 1 << 62)
    need = estimate_bytes(level)
    if need > limit:
        raise LevelTooLargeError(
            f"Level {level} has {4**level:,} triangles and needs about {need / 2**20:,.0f} MiB, "
            f"more than the {limit / 2**20:,.0f} MiB allowed; choose a lower level "
            "(the per-class counts stay exact at any level)."
        )
    return level


def child_roles(orbit: Orbit, count: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per parent class ``j < count`` (all ``K`` by default): role order of its new children
    ``(M, X, A)`` and ``(M, X, B)``.

    Scaled by 4, class ``j``'s edges are ``|PQ|² = a``, ``|PX|² = b``, ``|QX|² = c``, so in
    ``(M, X, A)``: ``|MX|² = 2b + 2c - a``, ``|XA|² = b``, ``|MA|² = c``, and in ``(M, X, B)``:
    ``|MX|²`` the same, ``|XB|² = c``, ``|MB|² = b``.

    A level-``m`` descent only splits classes ``0 … min(m, K) - 1``, so :func:`refine` and the
    raster ask for ``count = min(level, K)`` rows instead of all ``K`` (a needle has 20 000
    classes, a level-9 mesh uses 9 of them).  Rows are kept on the orbit and extended on demand.
    """
    K = orbit.K
    count = K if count is None else max(0, min(int(count), K))
    cache = orbit.cache.get("child_roles")
    have = 0 if cache is None else cache[0].shape[0]
    if have < count:
        ra = np.empty((count, 3), np.intp)
        rb = np.empty((count, 3), np.intp)
        if have:
            ra[:have], rb[:have] = cache
        triples = orbit.triples
        for j in range(have, count):
            a, b, c = triples[j]
            m = 2 * b + 2 * c - a
            ra[j] = exact.roles(m, b, c)  # vertices 0=M, 1=X, 2=A: e01=MX, e12=XA, e02=MA
            rb[j] = exact.roles(m, c, b)
        for r in (ra, rb):
            r.flags.writeable = False
        orbit.cache["child_roles"] = cache = (ra, rb)
    if cache is None:  # count == 0
        return np.empty((0, 3), np.intp), np.empty((0, 3), np.intp)
    ra, rb = cache
    return ra[:count].copy(), rb[:count].copy()


#: levels done by the subgrid pattern at the end of the descent (2: 16 grandchildren per face)
_TAIL = 2
#: parents per subgrid pass: its 16 output blocks (12 B per face) stay in the cache while their
#: three columns are written
_CHUNK = 1 << 15


def refine(triangle: Triangle, level: int, *, orbit: Orbit | None = None,
           max_bytes: int | None = None, max_classes: int = DEFAULT_MAX_CLASSES) -> Mesh:
    """The uniformly 4T-LE-refined mesh of ``triangle`` at ``level`` (``4^level`` faces).

    Raises :class:`LevelTooLargeError` when the level would not fit in memory.
    """
    level = check_level(level, max_bytes)
    if orbit is None:
        orbit = compute_orbit(triangle.squared_edges, max_classes)
    K = orbit.K
    d = min(level, _TAIL)
    shift = level + 1  # grid id i·2^shift + j (j <= n < 2^shift)
    n = 1 << level
    # a level-m face is of a class < min(m + 1, K) (next_index(j) <= j + 1): only those are
    # visited, not all K (a needle has 20 000 classes, a level-6 mesh 7 of them)
    nxt = [orbit.next_index(j) for j in range(min(level, K))]
    ra, rb = (r.tolist() for r in child_roles(orbit, min(level, K)))
    corner = (0, n << shift, n)  # vertices 0, 1, 2 at grid (0, 0), (n, 0), (0, n)
    P, Q, X = (np.array([corner[v]], np.int32) for v in triangle.roles())
    counts = [1]  # faces per class; segment j of P, Q, X holds the counts[j] faces of class j
    for _ in range(level - d):
        present = len(counts)
        new = [0] * min(present + 1, K)
        for j in range(present):
            new[j] += 2 * counts[j]
            new[nxt[j]] += 2 * counts[j]
        cursor = [0] * len(new)
        for c in range(1, len(new)):
            cursor[c] = cursor[c - 1] + new[c - 1]
        F = 4 * P.size
        cols = (np.empty(F, np.int32), np.empty(F, np.int32), np.empty(F, np.int32))
        s0 = 0
        for j in range(present):
            cnt = counts[j]
            if not cnt:
                continue
            p, q, x = P[s0:s0 + cnt], Q[s0:s0 + cnt], X[s0:s0 + cnt]
            s0 += cnt
            mid = p + q
            mid >>= 1
            a = p + x
            a >>= 1
            b = q + x
            b >>= 1
            nj = nxt[j]
            u, v = (mid, x, a), (mid, x, b)
            for cls, vs in ((j, (p, mid, a)), (j, (mid, q, b)), (nj, [u[r] for r in ra[j]]),
                            (nj, [v[r] for r in rb[j]])):
                o = cursor[cls]
                for col, vals in zip(cols, vs):
                    col[o:o + cnt] = vals
                cursor[cls] = o + cnt
        P, Q, X = cols
        counts = new
    blocks, final = _tail_blocks(counts, d, nxt, ra, rb, K)
    faces = np.empty((sum(final), 3), np.int32)
    starts = [0] * len(counts)
    for j in range(1, len(counts)):
        starts[j] = starts[j - 1] + counts[j - 1]
    for c0 in range(0, P.size, _CHUNK):  # the subgrid is the same for every class: all at once
        c1 = min(P.size, c0 + _CHUNK)
        sub = _subgrid(P[c0:c1], Q[c0:c1], X[c0:c1], shift, d, n + 1)
        for j, cnt in enumerate(counts):
            a, b = max(c0, starts[j]), min(c1, starts[j] + cnt)
            if a >= b:
                continue
            part = sub if (a, b) == (c0, c1) else {k: v[a - c0:b - c0] for k, v in sub.items()}
            for o, (t0, t1, t2) in blocks[j]:
                out = faces[o + a - starts[j]:o + b - starts[j]]
                out[:, 0] = part[t0]
                out[:, 1] = part[t1]
                out[:, 2] = part[t2]
    labels = np.empty(faces.shape[0], np.int32)
    o = 0
    for c, cnt in enumerate(final):
        labels[o:o + cnt] = c
        o += cnt
    return Mesh(_points(triangle, level), faces, labels, level)


def _tail_blocks(counts: list, d: int, nxt: list, ra: list, rb: list, K: int) -> tuple[list, list]:
    """The last ``d`` levels of the descent as blocks: per class ``j`` of the faces reached
    (``counts[j]`` of them), the output offset and subgrid points ``(a, b)`` of each of the
    ``4^d`` descendants of the whole class-``j`` segment; and the final count per class.

    The same recursion as the arrays', on one symbolic face per segment: ``P = (0, 0)``,
    ``Q = (2^d, 0)``, ``X = (0, 2^d)``."""
    D = 1 << d
    segs = [[(c, ((0, 0), (D, 0), (0, D)))] if cnt else [] for c, cnt in enumerate(counts)]
    for _ in range(d):
        new = [[] for _ in range(min(len(segs) + 1, K))]
        for j, seg in enumerate(segs):
            if not seg:
                continue
            k0, k1, k2, k3 = [], [], [], []
            A, B = ra[j], rb[j]
            for src, (p, q, x) in seg:
                m = ((p[0] + q[0]) >> 1, (p[1] + q[1]) >> 1)
                a = ((p[0] + x[0]) >> 1, (p[1] + x[1]) >> 1)
                b = ((q[0] + x[0]) >> 1, (q[1] + x[1]) >> 1)
                k0.append((src, (p, m, a)))
                k1.append((src, (m, q, b)))
                u, v = (m, x, a), (m, x, b)
                k2.append((src, (u[A[0]], u[A[1]], u[A[2]])))
                k3.append((src, (v[B[0]], v[B[1]], v[B[2]])))
            new[j] += k0 + k1
            new[nxt[j]] += k2 + k3
        segs = new
    blocks = [[] for _ in counts]
    final = [0] * len(segs)
    o = 0
    for c, seg in enumerate(segs):
        for src, tri in seg:
            blocks[src].append((o, tri))
            o += counts[src]
            final[c] += counts[src]
    return blocks, final


def _subgrid(p: np.ndarray, q: np.ndarray, x: np.ndarray, shift: int, d: int, w: int) -> dict:
    """Point index ``r(i) + j`` of each point ``P + a·U + b·V`` (``U = (Q-P)/2^d``,
    ``V = (X-P)/2^d``) of faces with grid ids ``p, q, x``: ``{(a, b): array}``.

    Along ``a`` the index steps by ``Ui·(w - i) - (Ui² - Ui)/2 + Uj`` (``i`` the row of the
    point), which itself steps by ``-Ui²`` (along ``b``: ``-Ui·Vi``); likewise along ``b``.
    Temporaries are reused in place: at level 10 this is most of the arithmetic of a call."""
    mask = (1 << shift) - 1
    iP = p >> shift
    jP = p & mask

    def steps(v):  # (i, j) of grid ids ``v`` from the corner's, in the subgrid's units
        i = v >> shift
        i -= iP
        i >>= d
        j = v & mask
        j -= jP
        j >>= d
        return i, j

    Ui, Uj = steps(q)
    Vi, Vj = steps(x)
    f = 2 * w + 1 - iP  # r(i) = i·(2w + 1 - i)/2
    f *= iP
    f >>= 1
    f += jP
    wi = np.subtract(w, iP, out=jP)
    del iP
    U2 = Ui * Ui
    V2 = Vi * Vi
    UV = Ui * Vi
    t = U2 - Ui
    t >>= 1
    da = Ui  # its step along a at (0, 0), in Ui's buffer
    da *= wi
    da -= t
    da += Uj
    np.subtract(V2, Vi, out=t)
    t >>= 1
    db = Vi  # the step along b at (0, 0)
    db *= wi
    db -= t
    db += Vj
    del t, wi, Uj, Vj
    D = 1 << d
    sub = {}
    for b in range(D + 1):
        sub[0, b] = f
        last = D - b
        if not last:
            break
        if last > 1:
            da_next = da - UV
        cur = f
        for a in range(1, last + 1):
            cur = cur + da
            sub[a, b] = cur
            if a < last:
                da -= U2
        f = f + db
        if last > 1:
            da = da_next
            db -= V2
    return sub


@dataclass(frozen=True)
class _Grid:
    """The barycentric coordinates ``i/n, j/n`` of one level's grid points, in point order."""

    s: np.ndarray
    t: np.ndarray


@functools.lru_cache(maxsize=2)
def _grid(level: int) -> _Grid:
    n = 1 << level
    w = n + 1
    i = np.arange(w, dtype=np.int64)
    row_start = i * w - i * (i - 1) // 2  # index of point (i, 0)
    ii = np.repeat(i, w - i)
    jj = np.arange(ii.size, dtype=np.int64) - row_start[ii]
    s, t = ii / n, jj / n
    s.flags.writeable = t.flags.writeable = False
    return _Grid(s, t)


#: rows of points per pass of :func:`_points` (its buffer: this many rows of complex128)
_ROWS = 64


def _points(triangle: Triangle, level: int) -> np.ndarray:
    """Grid points as the convex combinations ``(1-s-t)·v0 + s·v1 + t·v2``, ``s = i/n``,
    ``t = j/n``, evaluated as ``(s·v1 + t·v2) + (1-s-t)·v0``: every partial sum is bounded by the
    largest coordinate, so extreme vertices (±1e308) never overflow, and the corners are the
    vertices exactly.

    Point ``(i, j)`` is ``(A[i] + B[j]) + C[i + j]`` with ``A = s·v1``, ``B = t·v2``,
    ``C[i + j] = (1-s-t)·v0`` (``1-s-t = (n-i-j)/n`` exactly: all dyadic), each product rounded
    once; a point ``x + iy`` is one complex128, so both coordinates go in one call.  Rows are
    made ``_ROWS`` at a time as a rectangle (the part past a row's end is thrown away: it may
    overflow, harmlessly) and packed into the output by one concatenation."""
    n = 1 << level
    w = n + 1
    v = np.asarray(triangle.vertices, np.float64)
    k = np.arange(w, dtype=np.float64)
    k /= n
    A = (k[:, None] * v[1]).view(np.complex128)  # (w, 1)
    B = (k[:, None] * v[2]).view(np.complex128).ravel()
    C = np.zeros(2 * w, np.complex128)
    C[:w] = (k[::-1, None] * v[0]).view(np.complex128).ravel()
    H = np.ndarray((w, w), np.complex128, C, strides=(C.itemsize, C.itemsize))  # H[i, j] = C[i + j]
    pts = np.empty((w * (w + 1) // 2, 2), np.float64)
    z = pts.view(np.complex128).ravel()
    g = min(_ROWS, w)
    buf = np.empty(g * w, np.complex128)
    o = 0
    # numpy buffers a 2-d ufunc whose rows are shorter than its buffer (8192 elements), copying
    # every operand once more: buffers of 16 leave the rows of the rectangle unbuffered
    bufsize = np.setbufsize(16)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            for i0 in range(0, w, g):
                r = min(g, w - i0)
                m = w - i0
                rect = buf[:r * m].reshape(r, m)
                np.add(A[i0:i0 + r], B[:m], rect)
                np.add(rect, H[i0:i0 + r, :m], rect)
                size = r * m - r * (r - 1) // 2
                np.concatenate([rect[t, :m - t] for t in range(r)], out=z[o:o + size])
                o += size
    finally:
        np.setbufsize(bufsize)
    return pts


def grid_coordinates(level: int) -> np.ndarray:
    """``(P, 2)`` coordinates ``(s, t)`` of the level's grid points, in the order of
    :func:`refine`'s points: point ``i`` of a triangle ``v0, v1, v2`` is
    ``(1 - s - t)·v0 + s·v1 + t·v2``, so one affine map takes these to any triangle's points."""
    g = _grid(limits.check_level(level, "The mesh level", limits.MAX_MESH_LEVEL))
    return np.column_stack([g.s, g.t])


def topology_key(triangle: Triangle, orbit: Orbit, level: int) -> tuple:
    """What the faces and labels of ``refine(triangle, level, orbit=orbit)`` depend on: two
    triangles with equal keys have equal faces and labels (their points differ by an affine map,
    see :func:`grid_coordinates`).  A drag moves a vertex a little: the key mostly stays."""
    level = int(level)
    nk = min(level + 1, orbit.K)
    ra, rb = child_roles(orbit, min(level, orbit.K))
    return (level, triangle.roles(), ra.tobytes(), rb.tobytes(),
            tuple(orbit.next_index(j) for j in range(nk)))
