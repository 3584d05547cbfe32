"""The strip construction of Lemma 6 and Remark 7 (Figs. 4 and 5 of the paper, SPEC §5).

From a triangle with longest edge ``PQ`` and apex ``X`` (``P`` also ending the second-longest
edge), the next orbit triangle at twice the child's size is ``(P, X, X')`` with
``X' = P + Q - X``: it shares the edge ``PX`` and its edge ``PX'`` is a translate of the shortest
edge ``QX``.  So while the shortest edge stays the same the triangles sit between two parallel
lines ``r`` and ``s``; when a triangle's shortest edge changes, the pattern turns and that
triangle starts a new run with new lines.  All drawn triangles have the area of ``t_0`` scaled
to a unit longest edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import exact
from .orbit import Orbit

Point = tuple[float, float]


@dataclass(frozen=True)
class StripTriangle:
    index: int  # orbit class index
    vertices: tuple[Point, Point, Point]  # roles (P, Q, X)
    obtuse: bool
    run: int


@dataclass(frozen=True)
class Run:
    """Triangles ``first … last`` between the parallel lines ``r`` (their shortest edges' line
    through the first triangle's base) and ``s`` (through its apex)."""

    first: int
    last: int
    origin: Point  # the base vertex where the segment cos β starts, on r
    direction: Point  # unit vector along r and s
    normal: Point  # unit vector from r towards s
    height: float  # distance between r and s
    base: float  # length of the shortest edge: the pieces
    projection: float  # length of the longest edge's projection on r (= cos β for unit longest edge)
    phi: float  # projection / base (exact rational, shown as float)


@dataclass(frozen=True)
class Strip:
    triangles: tuple[StripTriangle, ...]
    runs: tuple[Run, ...]
    scale: float  # drawn length of t_0's longest edge (1)


def strip_construction(orbit: Orbit, max_triangles: int = 2000) -> Strip:
    """Geometry of the strip construction for the first ``max_triangles`` classes of the orbit.

    ``t_0`` is placed with its longest edge of length 1, its shortest edge on the x-axis (line
    ``r`` of Fig. 4) and its apex above.
    """
    triples = orbit.triples[:max_triangles]
    a, b, c = triples[0]
    # t_0: P end of longest+second, Q other end of longest, X apex; shortest edge QX on y = 0
    la, lc = 1.0, exact.sqrt_ratio(c, a)  # from the integers: no underflow for needles
    beta = orbit.classes[0].angles[1]  # angle at Q, between QP (longest) and QX (shortest)
    Q = (0.0, 0.0)
    X = (lc, 0.0)
    P = (la * math.cos(beta), la * math.sin(beta))
    verts = [(P, Q, X)]
    roles = exact.roles
    for k in range(1, len(triples)):
        Pk, Qk, Xk = verts[-1]
        a, b, c = triples[k - 1]
        # plain float pairs: a needle's drag redraws 50 of these per frame, numpy's small-array
        # arithmetic was most of it
        cand = (Pk, Xk, (Pk[0] + Qk[0] - Xk[0], Pk[1] + Qk[1] - Xk[1]))
        # squared edges of (P, X, X'): |PX|² = b, |XX'|² = 2b + 2c - a, |PX'|² = c
        p, q, x = roles(b, 2 * b + 2 * c - a, c)
        verts.append((cand[p], cand[q], cand[x]))
    # runs: a new one starts after a triangle whose shortest edge differs from its parent's
    run_of = [0]
    for k in range(1, len(triples)):
        turned = k >= 2 and triples[k - 1][2] != triples[k - 2][2]
        run_of.append(run_of[-1] + (1 if turned else 0))
    tris = tuple(
        StripTriangle(k, verts[k], t[0] > t[1] + t[2], run_of[k])  # exact.is_obtuse, inlined
        for k, t in enumerate(triples)
    )
    # run r holds the classes k with run_of[k] == r: a block of consecutive k (run_of never
    # decreases), found in one pass rather than one scan of every class per run
    starts = [0] + [k for k in range(1, len(triples)) if run_of[k] != run_of[k - 1]]
    ends = [k - 1 for k in starts[1:]] + [len(triples) - 1]
    runs = []
    for r, (s0, last) in enumerate(zip(starts, ends)):
        first = s0 if r == 0 else s0 - 1  # the turning triangle starts the run
        runs.append(_run(first, last, triples[first], verts[first]))
    return Strip(tris, tuple(runs), 1.0)


def _run(first: int, last: int, t: exact.Triple, v) -> Run:
    P, Q, X = (np.asarray(p) for p in v)
    a, b, c = t
    base_vec = X - Q  # the shortest edge
    base = float(np.hypot(*base_vec))
    # a shortest edge below the float range (a needle of angle < 1e-308) has no direction of its
    # own: draw the run along the x-axis rather than divide by zero
    d = base_vec / base if base > 0 else np.array([1.0, 0.0])
    nrm = np.array([-d[1], d[0]])
    if np.dot(P - Q, nrm) < 0:
        nrm = -nrm
    height = float(np.dot(P - Q, nrm))
    proj = float(abs(np.dot(P - Q, d)))
    if np.dot(P - Q, d) < 0:
        d = -d
    phi = exact.ratio(a + c - b, 2 * c)  # inf past the float range, never OverflowError
    return Run(first, last, (float(Q[0]), float(Q[1])), (float(d[0]), float(d[1])),
               (float(nrm[0]), float(nrm[1])), height, base, proj, phi)
