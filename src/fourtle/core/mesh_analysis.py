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
"""

from __future__ import annotations

import csv
import io
import json
import math
from bisect import bisect_right
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from . import exact
from .counts import counts_at
from .errors import FourtleError, MeshError
from .limits import check_level
from .orbit import Orbit, compute_orbit

#: default histogram bins of the smallest angle (degrees) and of the largest angle
SMALLEST_BINS = tuple(range(0, 61, 5))
LARGEST_BINS = tuple(range(60, 181, 10))
#: the highest level the mesh report computes (exact counts of 4^1000-triangle meshes)
MAX_MESH_LEVEL = 1000


def _grouped(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def _grid_integers(values: np.ndarray) -> list[int]:
    """Python integers ``n_i`` with ``values_i = n_i · 2^kmin`` exactly, one ``kmin`` for all."""
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    m, e = np.frexp(v)  # v = m·2^e, 0.5 <= |m| < 1 (also for subnormals)
    M = np.ldexp(m, 53).astype(np.int64)  # exact: a float has 53 significant bits
    k = e.astype(np.int64) - 53
    nz = M != 0
    if not nz.any():
        return [0] * v.size
    a = np.abs(M[nz])
    tz = np.log2((a & -a).astype(np.float64)).astype(np.int64)  # trailing zero bits (exact)
    kmin = int((k[nz] + tz).min())
    out = []
    for n, s in zip(M.tolist(), (k - kmin).tolist()):
        out.append(n << s if s >= 0 else n >> -s)  # n >> -s drops only zero bits
    return out


def element_triples(points: np.ndarray, triangles: np.ndarray) -> tuple[list, list]:
    """Reduced sorted exact squared edges of every triangle, and the degenerate ones.

    Returns ``(triples, degenerate)``: ``triples[e]`` is ``(a, b, c)`` with ``a >= b >= c`` and
    ``gcd = 1`` (``None`` for a degenerate element), ``degenerate`` the ``(e, reason)`` pairs.
    """
    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    P = pts.shape[0]
    ints = _grid_integers(pts[:, :2])
    X = np.array(ints[0::2] + [0], dtype=object)[:P]
    Y = np.array(ints[1::2] + [0], dtype=object)[:P]
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    x0, x1, x2, y0, y1, y2 = X[i0], X[i1], X[i2], Y[i0], Y[i1], Y[i2]
    dx01, dy01, dx02, dy02 = x1 - x0, y1 - y0, x2 - x0, y2 - y0
    dx12, dy12 = x2 - x1, y2 - y1
    c = dx01 * dx01 + dy01 * dy01  # opposite vertex 2
    b = dx02 * dx02 + dy02 * dy02  # opposite vertex 1
    a = dx12 * dx12 + dy12 * dy12  # opposite vertex 0
    cross = dx01 * dy02 - dy01 * dx02
    same = (i0 == i1) | (i1 == i2) | (i0 == i2)
    flat = (cross == 0) | same
    degenerate = []
    for e in np.flatnonzero(flat).tolist():
        if same[e]:
            v = tri[e]
            p = int(v[0]) if v[0] in (v[1], v[2]) else int(v[1])
            degenerate.append((e, f"two of its vertices are the same point ({_grouped(p)})"))
        else:
            degenerate.append((e, "its vertices are collinear"))
    if degenerate:  # keep the gcd below away from zeros
        a = a.copy()
        a[flat], b[flat], c[flat] = 1, 1, 1
    g = np.gcd(np.gcd(a, b), c)
    sd = exact.sort_desc
    triples = [sd(p, q, r) for p, q, r in zip((a // g).tolist(), (b // g).tolist(), (c // g).tolist())]
    for e, _ in degenerate:
        triples[e] = None
    return triples, degenerate


def _bin_index(deg: float, edges: list) -> int:
    """Index of the bin ``[edges[i], edges[i+1])`` holding ``deg`` (the last bin closed)."""
    i = bisect_right(edges, round(deg, 9)) - 1
    return min(max(i, 0), len(edges) - 2)


@dataclass
class MeshReport:
    """Everything the report of a mesh says; ``to_json()`` is the CLI's ``--json``."""

    path: str | None
    n_elements: int
    element_ids: np.ndarray
    skipped: list
    notes: list
    level: int
    threshold_deg: float
    shapes: list  # distinct reduced triples, in order of first appearance
    multiplicity: list
    orbits: list
    element_shape: np.ndarray  # (T,) index into shapes
    shape_info: list  # dicts per shape: K, cycle_start, ending_case, angles …
    distinct_shapes_ever: int
    smallest_angle_deg: dict
    worst_where: dict
    histogram: dict
    histogram_largest: dict
    fraction_below: dict
    class_counts: dict = field(repr=False)  # triple -> exact count at level m
    limit_shares: dict = field(repr=False)  # triple -> its share of the mesh in the limit, over 2·n_elements

    @property
    def limit_fractions(self) -> dict:
        """Corollary 11 for the whole mesh: triple -> exact fraction of its triangles in the limit."""
        d = 2 * self.n_elements
        return {u: Fraction(v, d) for u, v in self.limit_shares.items()}

    @property
    def K_max(self) -> int:
        return max(s["K"] for s in self.shape_info)

    @property
    def K_distribution(self) -> dict:
        c = Counter()
        for s, w in zip(self.shape_info, self.multiplicity):
            c[s["K"]] += w
        return dict(sorted(c.items()))

    @property
    def degrading_elements(self) -> list[int]:
        bad = {i for i, s in enumerate(self.shape_info) if s["degrades"]}
        return [int(self.element_ids[e]) for e, s in enumerate(self.element_shape.tolist()) if s in bad]

    def element_rows(self):
        """One row per element: its number in the file, its shape and what its orbit says."""
        for e, s in enumerate(self.element_shape.tolist()):
            yield int(self.element_ids[e]), s, self.shape_info[s]

    def as_dict(self) -> dict:
        return {
            "file": self.path,
            "elements": self.n_elements,
            "skipped": [{"element": e, "reason": r} for e, r in self.skipped],
            "notes": list(self.notes),
            "distinct_shapes": len(self.shapes),
            "distinct_shapes_ever": self.distinct_shapes_ever,
            "K_max": self.K_max,
            "K_distribution": {str(k): n for k, n in self.K_distribution.items()},
            "level": self.level,
            "triangles_at_level": self.n_elements * 4**self.level,
            "classes_at_level": len(self.class_counts),
            "smallest_angle_deg": dict(self.smallest_angle_deg),
            "worst_element": dict(self.worst_where),
            "threshold_deg": self.threshold_deg,
            "fraction_below_threshold": {k: float(v) for k, v in self.fraction_below.items()},
            "fraction_below_threshold_exact": {k: f"{v.numerator}/{v.denominator}"
                                               for k, v in self.fraction_below.items()},
            "degrading_elements": self.degrading_elements,
            "histogram": self.histogram,
            "histogram_largest": self.histogram_largest,
            "limit_classes": len(self.limit_shares),
        }

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), indent=2, ensure_ascii=False) + "\n"

    # ------------------------------------------------------------------ CSV tables
    def csv(self, table: str) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        if table == "elements":
            w.writerow(["element", "shape", "K", "cycle_start", "ending_case", "alpha_now_deg",
                        "alpha_min_ever_deg", "alpha_max_deg", "alpha_limit_bulk_deg", "improves", "degrades"])
            for e, s, i in self.element_rows():
                w.writerow([e, s, i["K"], i["cycle_start"], i["ending_case"], _f(i["alpha_now_deg"]),
                            _f(i["alpha_min_deg"]), _f(i["alpha_max_deg"]), _f(i["alpha_limit_bulk_deg"]),
                            int(i["improves"]), int(i["degrades"])])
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


def _f(x: float) -> str:
    return f"{x:.6f}"


def _deg(t: exact.Triple) -> tuple[float, float]:
    """``(smallest, largest)`` angle of a class in degrees."""
    g, _, al = exact.angles(t)
    return math.degrees(al), math.degrees(g)


def analyze_mesh(mesh, level: int = 0, *, threshold_deg: float = 20.0,
                 bins=SMALLEST_BINS, bins_largest=LARGEST_BINS) -> MeshReport:
    """The exact report of a :class:`~fourtle.io.mesh_read.TriMesh` at refinement level ``level``."""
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
    return MeshReport(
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
