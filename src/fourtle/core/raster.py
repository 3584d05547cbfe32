"""Which face of the level-``m`` uniform 4T-LE mesh holds a point, for many points at once.

A picture of the refined mesh does not need the mesh: descend the 4T-LE tree from each pixel's
barycentric coordinates.  In the role order ``(P, Q, X)`` of :mod:`fourtle.core.mesh` a face with
midpoints ``M`` of ``PQ``, ``A`` of ``PX``, ``B`` of ``QX`` has children ``(P, M, A)`` (where
``λP ≥ ½``), ``(M, Q, B)`` (``λQ ≥ ½``) and, in the middle, ``(M, X, A)`` (``λP ≥ λQ``) and
``(M, X, B)``; a point's barycentric coordinates in the child are affine in those in the parent
(each doubles).  The coordinates are integers over ``D = 2⁶⁰`` (the point rounded by at most
``2⁻⁶⁰`` of ``t₀``'s size), so every step is exact int64 arithmetic: the answer is exact at any
level, and costs one vectorized pass per level over the points, whatever the level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .limits import check_level
from .mesh import child_roles
from .orbit import Orbit
from .triangle import Triangle

#: the common denominator of the barycentric coordinates
DENOMINATOR_BITS = 60
#: face ids (one base-4 digit per level) fit an int64 up to this level
MAX_ID_LEVEL = 31
#: deepest level a picture descends to: past 2⁶⁰ the rounded points sit on the grid and every
#: deeper face is classified exactly as that grid point
MAX_RASTER_LEVEL = 200


@dataclass(frozen=True)
class Located:
    """Per point: ``inside`` t₀, the class ``labels`` of its face (−1 outside), and ``ids`` of the
    face containing it at ``id_level`` (its path of children in base 4; −1 outside)."""

    inside: np.ndarray
    labels: np.ndarray
    ids: np.ndarray
    id_level: int


def _float_barycentric(triangle: Triangle, x, y) -> tuple[np.ndarray, np.ndarray]:
    """``(λQ, λX)`` of the points in role order ``(P, Q, X)``, in floating point."""
    p, q, xr = triangle.roles()
    v = np.asarray(triangle.vertices, np.float64)
    # on coordinates scaled by a power of two (exact) to below 1: the ratios do not change, and
    # the products of a 1e300 triangle's coordinates no longer overflow (nor a 1e-320 one's vanish)
    k = -math.frexp(float(np.abs(v).max()))[1]
    v = np.ldexp(v, k)
    P, Q, X = v[p], v[q], v[xr]
    e1, e2 = Q - P, X - P
    det = e1[0] * e2[1] - e1[1] * e2[0]
    with np.errstate(all="ignore"):
        dx = np.ldexp(np.asarray(x, np.float64), k) - P[0]
        dy = np.ldexp(np.asarray(y, np.float64), k) - P[1]
        return (dx * e2[1] - dy * e2[0]) / det, (e1[0] * dy - e1[1] * dx) / det


def barycentric(triangle: Triangle, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(N, 3)`` int64 barycentric numerators over ``2⁶⁰`` of the points, in role order ``(P, Q, X)``.

    Points outside the triangle are clipped onto it (:func:`locate` reports them as outside).
    """
    lq, lx = _float_barycentric(triangle, x, y)
    D = float(1 << DENOMINATOR_BITS)
    nq = np.clip(np.nan_to_num(lq) * D, 0, D).astype(np.int64)
    nx = np.minimum(np.clip(np.nan_to_num(lx) * D, 0, D).astype(np.int64), (1 << DENOMINATOR_BITS) - nq)
    out = np.empty((nq.size, 3), np.int64)
    out[:, 1], out[:, 2] = nq.ravel(), nx.ravel()
    out[:, 0] = (1 << DENOMINATOR_BITS) - out[:, 1] - out[:, 2]
    return out


def inside_triangle(triangle: Triangle, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Whether each point lies in the closed triangle (floating point, for drawing)."""
    lq, lx = _float_barycentric(triangle, x, y)
    return (lq >= 0) & (lx >= 0) & (lq + lx <= 1)


def locate(triangle: Triangle, orbit: Orbit, level: int, x, y, *, id_level: int | None = None) -> Located:
    """The class of the level-``level`` face holding each point ``(x[i], y[i])`` (exact, see above).

    ``id_level`` (default ``min(level, 31)``) is the level whose face ids are returned, e.g. to
    draw that level's outlines where neighbouring pixels differ.
    """
    level = check_level(level, "The level", MAX_RASTER_LEVEL)
    id_level = min(level, MAX_ID_LEVEL) if id_level is None else check_level(id_level, "The id level",
                                                                             min(level, MAX_ID_LEVEL))
    x = np.asarray(x, np.float64).ravel()
    y = np.asarray(y, np.float64).ravel()
    inside = inside_triangle(triangle, x, y)
    idx = np.flatnonzero(inside)
    lam = barycentric(triangle, x[idx], y[idx])
    lp, lq, lx = lam[:, 0].copy(), lam[:, 1].copy(), lam[:, 2].copy()
    D = np.int64(1 << DENOMINATOR_BITS)
    K = orbit.K
    nxt = np.array([orbit.next_index(j) for j in range(K)], np.intp)
    ra, rb = child_roles(orbit, min(level, orbit.K))  # j < min(level, K) during the descent
    # per class: which of (M, X, other) becomes P', Q', X' in the A and in the B child
    ra_t, rb_t = [np.ascontiguousarray(r.T) for r in (ra, rb)]
    j = np.zeros(idx.size, np.intp)
    ids = np.zeros(idx.size, np.int64)
    for m in range(level):
        cp = 2 * lp >= D
        cq = ~cp & (2 * lq >= D)
        corner = cp | cq
        ca = ~corner & (lp >= lq)
        # the middle children: coordinates in (M, X, A) or (M, X, B), then in their role order
        bm = np.where(ca, 2 * lq, 2 * lp)
        d = lp - lq
        bx = np.where(ca, lx - d, lx + d)
        bo = np.abs(2 * d)
        sel = [np.where(ca, ra_t[k][j], rb_t[k][j]) for k in range(3)]
        mids = [np.choose(s_, (bm, bx, bo)) for s_ in sel]
        lp, lq, lx = (np.where(cp, 2 * lp - D, np.where(cq, 2 * lp, mids[0])),
                      np.where(cp, 2 * lq, np.where(cq, 2 * lq - D, mids[1])),
                      np.where(corner, 2 * lx, mids[2]))
        if m < id_level:
            ids = ids * 4 + np.where(cp, 0, np.where(cq, 1, np.where(ca, 2, 3)))
        j = np.where(corner, j, nxt[j])
    labels = np.full(x.size, -1, np.int32)
    labels[idx] = j
    out_ids = np.full(x.size, -1, np.int64)
    out_ids[idx] = ids
    return Located(inside, labels, out_ids, id_level)


def outline_level(level: int, face_pixels: float, min_pixels: float = 6.0) -> int | None:
    """The finest level ``≤ level`` whose faces are at least ``min_pixels`` across on screen.

    ``face_pixels`` is the size of ``t₀`` on screen; a level-``m`` face is ``2^m`` times smaller.
    None when even ``t₀`` is too small for outlines.
    """
    if face_pixels < min_pixels:
        return None
    m = 0
    while m < level and face_pixels / 2 ** (m + 1) >= min_pixels:
        m += 1
    return min(m, MAX_ID_LEVEL)


def outline_ink(points: np.ndarray, faces: np.ndarray) -> float:
    """How much of a picture one-pixel outlines of a mesh cover: the length of its edges over its
    area, with ``points`` in pixels (each inner edge counted once, as the two faces share it).

    A flat mesh stretched to fill its view has faces far thinner than ``t₀`` on screen: its
    outlines are judged by the ink they put down, not by the size of ``t₀``.
    """
    p = np.asarray(points, np.float64)[np.asarray(faces)]
    e = np.roll(p, -1, axis=1) - p
    with np.errstate(all="ignore"):
        length = np.hypot(e[..., 0], e[..., 1]).sum() / 2
        area = np.abs(e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0]).sum() / 2
        ink = length / area
    return float(ink) if np.isfinite(ink) else math.inf


def outline_level_by_ink(level: int, ink: float, at_level: int, max_ink: float) -> int | None:
    """The finest level ``≤ level`` whose outlines cover at most ``max_ink`` of the picture, given
    the ink of level ``at_level``'s (:func:`outline_ink`): each level halves the faces' sizes and
    doubles the ink.  None when not even level 1's outlines fit (level 0's are the triangle's)."""
    if not (ink > 0 and math.isfinite(ink)):
        return None
    m = 0
    while m < min(level, MAX_ID_LEVEL) and ink * 2.0 ** (m + 1 - at_level) <= max_ink:
        m += 1
    return m or None
