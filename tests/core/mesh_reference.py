"""The reference for tests/core/test_mesh.py: src/fourtle/core/mesh.py as it was before issue 20 item 4
(commit f7ce59c, imports made absolute), kept so the faster code is compared with it.

Uniform 4T-LE refinement of one triangle as an indexed mesh, vectorized with numpy.

Every vertex of the level-``L`` mesh is a midpoint of an edge one level up, so all vertices lie
on the regular grid of barycentric coordinates with denominator ``n = 2^L``; the mesh is
conforming and uses every grid point.  Faces are tracked as grid ids ``i·(n+1) + j`` (linear in
the grid coordinates, so a midpoint's id is the mean of two ids) with their vertices in role
order ``(P, Q, X)``: ``PQ`` the longest edge, ``P`` also ending the second-longest edge, ``X``
the apex.  A class-``j`` face with midpoints ``M`` of ``PQ``, ``A`` of ``PX``, ``B`` of ``QX``
has children ``(P, M, A)`` and ``(M, Q, B)`` (similar to it, roles kept) and ``(M, X, A)``,
``(M, X, B)`` (class ``next(j)``, roles from that class's exact squared edges).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from fourtle.core import exact, limits
from fourtle.core.errors import LevelTooLargeError
from fourtle.core.orbit import DEFAULT_MAX_CLASSES, Orbit, compute_orbit
from fourtle.core.triangle import Triangle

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
        from fourtle.core.png import class_colors, mesh_picture

        return mesh_picture(self.points, self.faces, class_colors(self.labels))

    def _repr_html_(self) -> str:
        from fourtle.core.png import html_figure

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


def refine(triangle: Triangle, level: int, *, orbit: Orbit | None = None,
           max_bytes: int | None = None, max_classes: int = DEFAULT_MAX_CLASSES) -> Mesh:
    """The uniformly 4T-LE-refined mesh of ``triangle`` at ``level`` (``4^level`` faces).

    Raises :class:`LevelTooLargeError` when the level would not fit in memory.
    """
    level = check_level(level, max_bytes)
    if orbit is None:
        orbit = compute_orbit(triangle.squared_edges, max_classes)
    n = 1 << level
    grid = _grid(level)
    # level 0: vertices 0, 1, 2 at grid (0,0), (n,0), (0,n); roles from the exact edges
    grid_id = [0, n * grid.w, n]
    p0, q0, x0 = triangle.roles()
    P = np.array([grid_id[p0]], grid.dtype)
    Q = np.array([grid_id[q0]], grid.dtype)
    X = np.array([grid_id[x0]], grid.dtype)
    # a level-m face is of a class < min(m + 1, K) (next_index(j) <= j + 1): count only those,
    # not all K (a needle has 20 000 classes, a level-6 mesh 7 of them)
    nk = min(level + 1, orbit.K)
    counts = [1] + [0] * (nk - 1)
    if level == 0:
        faces = grid.lut[np.stack([P, Q, X], axis=1)]
        return Mesh(_points(triangle, grid), faces, np.zeros(1, np.int32), 0)
    ra, rb = child_roles(orbit, min(level, orbit.K))
    # faces are kept grouped by class: segment j holds counts[j] faces of class j.  The last
    # level writes compact vertex indices straight into the output (the lookup then touches
    # each parent's six vertices once instead of each child's three).
    for m in range(level):
        last = m == level - 1
        present = range(min(m + 1, orbit.K))
        new = [0] * nk
        for j in present:
            new[j] += 2 * counts[j]
            new[orbit.next_index(j)] += 2 * counts[j]
        cursor = np.concatenate([[0], np.cumsum(new)]).tolist()[:-1]
        F = 4 * P.size
        if last:
            faces = np.empty((F, 3), np.int32)
            cols = (faces[:, 0], faces[:, 1], faces[:, 2])
        else:
            cols = (np.empty(F, grid.dtype), np.empty(F, grid.dtype), np.empty(F, grid.dtype))
        s0 = 0
        for j in present:
            cnt = counts[j]
            if not cnt:
                continue
            p, q, x = P[s0:s0 + cnt], Q[s0:s0 + cnt], X[s0:s0 + cnt]
            s0 += cnt
            mid, a, b = (p + q) >> 1, (p + x) >> 1, (q + x) >> 1
            if last:
                lut = grid.lut
                p, q, x, mid, a, b = lut[p], lut[q], lut[x], lut[mid], lut[a], lut[b]
            nj = orbit.next_index(j)
            blocks = ((j, (p, mid, a)), (j, (mid, q, b)),
                      (nj, tuple((mid, x, a)[r] for r in ra[j])),
                      (nj, tuple((mid, x, b)[r] for r in rb[j])))
            for cls, vs in blocks:
                o = cursor[cls]
                for col, vals in zip(cols, vs):
                    col[o:o + cnt] = vals
                cursor[cls] = o + cnt
        if not last:
            P, Q, X = cols
        counts = new
    labels = np.repeat(np.arange(nk, dtype=np.int32), counts)
    return Mesh(_points(triangle, grid), faces, labels, level)


@dataclass(frozen=True)
class _Grid:
    """The barycentric grid of one level: grid id ``i·w + j`` to compact index, and ``i/n, j/n``."""

    w: int
    dtype: type
    lut: np.ndarray
    s: np.ndarray
    t: np.ndarray


@functools.lru_cache(maxsize=2)
def _grid(level: int) -> _Grid:
    n = 1 << level
    w = n + 1
    i = np.arange(w, dtype=np.int64)
    row_start = i * w - i * (i - 1) // 2  # compact index of (i, 0)
    ii = np.repeat(i, w - i)
    jj = np.arange(ii.size, dtype=np.int64) - row_start[ii]
    lut = np.zeros(w * w, np.int32)
    lut[ii * w + jj] = np.arange(ii.size, dtype=np.int32)
    for a in (lut, ii, jj):
        a.flags.writeable = False
    s, t = ii / n, jj / n
    s.flags.writeable = t.flags.writeable = False
    return _Grid(w, np.int32 if w * w < 2**31 else np.int64, lut, s, t)


def _points(triangle: Triangle, grid: _Grid) -> np.ndarray:
    """Grid points as the convex combinations ``(1-s-t)·v0 + s·v1 + t·v2``: every partial sum
    is bounded by the largest coordinate, so extreme vertices (±1e308) never overflow, and the
    corners are the vertices exactly."""
    v = np.asarray(triangle.vertices, np.float64)
    pts = np.empty((grid.s.size, 2), np.float64)
    w0 = np.subtract(1.0, grid.s)  # 1 - s - t is exact: s, t are dyadic, denominator 2**level
    w0 -= grid.t
    tmp = np.empty(grid.s.size, np.float64)
    for k in range(2):  # one coordinate at a time, written straight into the output's column
        col = pts[:, k]
        np.multiply(grid.s, v[1, k], out=col)
        np.multiply(grid.t, v[2, k], out=tmp)
        col += tmp
        np.multiply(w0, v[0, k], out=tmp)
        col += tmp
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
