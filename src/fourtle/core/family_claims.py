"""The published claims on the longest-edge family, evaluated for one triangle and its class graph.

Each claim (LITERATURE.md) is evaluated on the class graph of :mod:`.class_graph` and reported as
a :class:`Claim` (the paper's :class:`.bounds.Bound` with a ``status``):

================  ==========================  ==========================================================
partition         key                         claim, source
================  ==========================  ==========================================================
bisection         ``finite_classes``          finitely many classes: Stynes (1980); Adler, Math. Comp. 40
                                              (1983); Perdomo & Plaza, Cent. Eur. J. Math. 12 (2014)
bisection         ``alpha_half``              every angle ≥ α₀/2: Rosenberg & Stenger, Math. Comp. 29 (1975)
trisection        ``alpha_over_c``            every angle ≥ α₀/c, c = (π/3)/arctan(√3/11) ≈ 6.7052:
                                              Perdomo & Plaza, Appl. Math. Comput. 221 (2013)
trisection        ``infinite_classes``        infinitely many classes except the 1 : √2 : √3 right triangle
                                              and the two others of its graph: Perdomo & Plaza, Axioms
                                              12:913 (2023)
n-section, n ≥ 4  ``degenerate``              the smallest angle per level tends to 0: Perdomo & Plaza,
                                              Appl. Math. Comput. 219 (2012)
4T-LE             ``finite_classes``          finitely many classes: the paper (Plaza et al., CAGD 21
                                              (2004), Theorem 3)
4T-LE             ``alpha_half``              every angle ≥ α₀/2, the Rosenberg–Stenger bound the paper cites
================  ==========================  ==========================================================

How each is decided (``status``):

* ``holds`` / ``fails``: decided, exactly unless :attr:`Claim.exact` is False;
* ``holds so far``: true of every class found, but the graph was capped (more classes, or levels,
  than searched), so only the classes found are known — never reported as plain ``holds``;
* ``not decided``: a finiteness claim on a capped graph ("more than K classes");
* ``too close to call``: a bound decided in floating point within :data:`MARGIN` of the value.

Angles of classes are compared **exactly on the integer triples at any scale** (the classes of a
bisection or trisection have different areas, so the comparison of equal-area triples in
:mod:`.exact` does not apply): with ``D = 16·Area²`` and ``s = a + b − c``, ``tan² α = D/s²``
(:func:`.exact.compare_alpha`, :func:`.exact.compare_alpha_half`).  The trisection
bound α₀/c is transcendental for a general α₀ and is decided in floating point with the stated
margin; for the equilateral triangle α₀/c = arctan(√3/11), and ``α ≥ arctan(√3/11)`` is the
integer test ``121·D ≥ 3·s²`` (:func:`compare_trisection_equilateral`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

from . import exact
from .bounds import Bound
from .class_graph import ClassGraph, class_graph, support_levels
from .errors import InvalidInputError
from .partition import FOUR_T_LE, TRISECTION, Partition, Triple, get, reduce_sorted

#: c of Perdomo & Plaza (2013): every angle of the LE trisection is at least α₀/c
C_TRISECTION = (math.pi / 3) / math.atan(math.sqrt(3) / 11)
#: a bound decided in floating point is "too close to call" when the angle is within this
#: relative margin of it (the float angles are good to a few ulps, 1e-16 relative)
MARGIN = 1e-12
#: the 1 : √2 : √3 right triangle (squared edges 3 : 2 : 1), the trisection's finite exception
EXCEPTION_1_SQRT2_SQRT3: Triple = (3, 2, 1)

#: default caps: classes for the finite partitions, levels for the others (core.limits: quoted by
#: `fourtle audit --help`, which imports no numpy)
from .limits import CLAIMS_DEFAULT_MAX_CLASSES as DEFAULT_MAX_CLASSES  # noqa: E402
from .limits import CLAIMS_DEFAULT_NSECTION_LEVELS as DEFAULT_NSECTION_LEVELS  # noqa: E402
from .limits import CLAIMS_DEFAULT_TRISECTION_LEVELS as DEFAULT_TRISECTION_LEVELS  # noqa: E402

HOLDS, FAILS, SO_FAR, UNDECIDED, CLOSE = "holds", "fails", "holds so far", "not decided", "too close to call"
STATUSES = (HOLDS, SO_FAR, FAILS, UNDECIDED, CLOSE)

REF_FINITE_BISECTION = ("Stynes (1980); Adler, Math. Comp. 40 (1983); "
                        "Perdomo & Plaza, Cent. Eur. J. Math. 12 (2014)")
REF_ROSENBERG_STENGER = "Rosenberg & Stenger, Math. Comp. 29 (1975)"
REF_TRISECTION_BOUND = "Perdomo & Plaza, Appl. Math. Comput. 221 (2013)"
REF_TRISECTION_INFINITE = "Perdomo & Plaza, Axioms 12:913 (2023)"
REF_NSECTION = "Perdomo & Plaza, Appl. Math. Comput. 219 (2012)"
REF_4TLE_FINITE = "Plaza et al., CAGD 21 (2004), Thm 3"


# ====================================================================== exact comparisons
def _s(t: Triple) -> int:
    return t[0] + t[1] - t[2]


#: the smallest angles of two sorted triples of any scale compared exactly (the classes of a
#: bisection or trisection have different areas): ``tan² α = D/s²``
compare_alpha = exact.compare_alpha
#: sign of ``α(t) − α(u)/2`` for two sorted triples of any scale, exact
compare_alpha_half = exact.compare_alpha_half


def compare_trisection_equilateral(t: Triple) -> int:
    """Sign of ``α(t) − arctan(√3/11)`` (the trisection bound α₀/c of the equilateral triangle,
    α₀ = π/3), exact: ``tan² α = D/s²`` against ``3/121``."""
    x = 121 * exact.area16(*t) - 3 * _s(t) ** 2
    return (x > 0) - (x < 0)


#: the float angles' relative error is a few ulps; classes whose float smallest angle is within
#: this factor of the float minimum are compared exactly
_PREFILTER = 1e-9


def smallest_class(graph: ClassGraph, among: Sequence[int] | None = None) -> int:
    """Index of a class (of ``among``, default all) with the smallest smallest angle, decided
    exactly at any scale (:func:`compare_alpha`); the first such in index order.

    The graph's float angles (:attr:`.ClassGraph.angles`, good to a few ulps at any size) pick the
    candidates within :data:`_PREFILTER` of the float minimum; only those are compared on the
    integers (a deep trisection class has tens of thousands of bits: comparing all 10⁵ classes
    exactly took minutes, the candidates take microseconds).
    """
    ang = graph.angles
    idx = range(graph.K) if among is None else sorted(among)
    m = min(ang[i][2] for i in idx)
    lim = m * (1 + _PREFILTER) if m > exact.TINIEST else math.inf  # below the float range: all
    tr = graph.triples
    it = iter([i for i in idx if ang[i][2] <= lim])
    best = next(it)
    for i in it:
        if compare_alpha(tr[i], tr[best]) < 0:
            best = i
    return best


def smallest_per_level(graph: ClassGraph, level: int) -> list[int]:
    """Per level ``0 … level``, a present class with the smallest smallest angle (exact)."""
    return [smallest_class(graph, s) for s in support_levels(graph, level)]


def alpha_deg(t: Triple) -> float:
    """The smallest angle of a sorted triple, in degrees (float, for showing)."""
    return math.degrees(exact.angles(t)[2])


# ====================================================================== results
@dataclass(frozen=True)
class Claim(Bound):
    """A published claim on a partition evaluated for one triangle (see the module docstring).

    ``holds`` is True for ``holds`` and ``holds so far``, False for ``fails``, None when not
    decided or too close to call.  ``witness`` is the class the observed value is of (sorted
    squared edges), ``t0`` the triangle's class: with them a ``holds`` can be recomputed.
    ``details`` holds claim-specific numbers (per-level angles, the cap), JSON-ready.
    """

    status: str = HOLDS
    t0: Triple | None = None
    witness: Triple | None = None
    details: dict = field(default_factory=dict, compare=False, hash=False)

    @property
    def decided(self) -> bool:
        return self.status in (HOLDS, FAILS)

    def to_json(self) -> dict[str, Any]:
        d = super().to_json()
        d.update({"key": self.key, "title": self.title, "status": self.status, "decided": self.decided,
                  "t0": None if self.t0 is None else list(self.t0),
                  "witness": None if self.witness is None else list(self.witness)})
        d.update(self.details)
        return d


@dataclass(frozen=True)
class ClaimSet:
    """Every claim on ``partition`` for the triangle of class ``t0``, with the graph they read."""

    partition: Partition
    t0: Triple
    graph: ClassGraph
    claims: dict[str, Claim]
    note: str = ""

    def to_json(self) -> dict[str, Any]:
        g = self.graph
        return {"partition": self.partition.key, "t0": list(self.t0), "classes": g.K, "finite": g.finite,
                "cap": g.cap, "complete_depth": g.complete_depth, "note": self.note,
                "claims": {k: c.to_json() for k, c in self.claims.items()}}


#: each claim as stated (one shape's :attr:`Claim.claim` may be the case that applies to it)
CLAIM_TEXT = {
    "finite_classes": "the class graph is finite",
    "alpha_half": "α ≥ α₀/2 for every class",
    "alpha_over_c": "α ≥ α₀/c, c = (π/3)/arctan(√3/11) ≈ 6.7052",
    "infinite_classes": "infinitely many classes, except the 1 : √2 : √3 right triangle and the two others "
                        "of its graph (3 classes)",
    "degenerate": "the smallest angle per level tends to 0",
}


def claim_keys(partition: Partition | str) -> tuple[str, ...]:
    """The claims audited for ``partition``, in report order (none for 7T-LE)."""
    p = get(partition)
    if p.key in ("bisection", "4t-le"):
        return ("finite_classes", "alpha_half")
    if p.key == "trisection":
        return ("alpha_over_c", "infinite_classes")
    if p.key.startswith("nsection:"):
        return ("degenerate",)
    return ()


def cap_text(graph: ClassGraph) -> str:
    """What the search stopped at, in words ("" when it closed)."""
    if graph.finite:
        return ""
    if graph.cap is not None:
        # the search stops when the next class's children would take it past the cap: there
        # are more classes than the cap, of which graph.K were found
        return f"more than {graph.cap:,} classes (the cap; {graph.K:,} found)"
    return f"{graph.K:,} classes to level {graph.complete_depth}: the level cap reached"


@lru_cache(maxsize=1)
def trisection_exception() -> tuple[Triple, ...]:
    """The classes of the 1 : √2 : √3 triangle's trisection graph (the claimed finite exception)."""
    g = class_graph(EXCEPTION_1_SQRT2_SQRT3, TRISECTION, max_classes=1000)
    return g.triples


def search(t0: Sequence[int], partition: Partition | str, *, max_classes: int = DEFAULT_MAX_CLASSES,
           levels: int | None = None, cancel=None) -> ClassGraph:
    """The class graph the claims read: capped at ``max_classes`` classes, and for trisection and
    n-section (n ≥ 4, infinite) also at ``levels`` levels (their defaults when None)."""
    p = get(partition)
    if levels is None and p.key == "trisection":
        levels = DEFAULT_TRISECTION_LEVELS
    elif levels is None and p.key.startswith("nsection:"):
        levels = DEFAULT_NSECTION_LEVELS
    if p.key in ("bisection", "4t-le", "7t-le"):
        levels = None  # finite partitions: a class cap only, so finiteness can be seen
    return class_graph(t0, p, max_classes=max_classes, max_depth=levels, cancel=cancel)


def evaluate(t0: Sequence[int], partition: Partition | str, *, max_classes: int = DEFAULT_MAX_CLASSES,
             levels: int | None = None, graph: ClassGraph | None = None, cancel=None) -> ClaimSet:
    """Every claim on ``partition`` for the triangle with squared edges ``t0`` (any order, scale).

    ``graph`` reuses a class graph already searched (its caps are the ones reported).
    """
    p = get(partition)
    a, b, c = (int(x) for x in t0)
    exact.check_nondegenerate(*exact.sort_desc(a, b, c))
    t = reduce_sorted(a, b, c)
    if graph is None:
        graph = search(t, p, max_classes=max_classes, levels=levels, cancel=cancel)
    elif graph.triples[0] != t or graph.partition.key != p.key:
        raise InvalidInputError("The class graph given is not this triangle's under this partition.")
    out: dict[str, Claim] = {}
    for key in claim_keys(p):
        out[key] = _EVALUATORS[key](t, p, graph)
    note = "" if out else (f"no published claim on {p.label}'s classes is audited "
                           "(Márquez et al. 2008 compare its self-improvement with 4T-LE's)")
    return ClaimSet(p, t, graph, out, note)


# ---------------------------------------------------------------------- the claims
def _finite(t: Triple, p: Partition, g: ClassGraph) -> Claim:
    ref = REF_4TLE_FINITE if p.is_4tle else REF_FINITE_BISECTION
    if g.finite:
        status, holds, note = HOLDS, True, f"the graph closed with {g.K:,} classes"
    else:
        status, holds, note = UNDECIDED, None, f"not decided: {cap_text(g)}"
    return Claim("finite_classes", "Finitely many classes", "the class graph is finite", ref,
                 "finite", g.K, holds, "none stated", True, "classes", note, True,
                 status=status, t0=t, details={"finite": g.finite, "cap": g.cap})


def _alpha_half(t: Triple, p: Partition, g: ClassGraph) -> Claim:
    w = g.triples[smallest_class(g)]
    sign = compare_alpha_half(w, t)
    if sign < 0:
        status, holds = FAILS, False
    else:
        status, holds = (HOLDS, True) if g.finite else (SO_FAR, True)
    note = "exact: α₀ ≤ 2·α_min compared by tangents on the integers"
    if not g.finite:
        note += f"; over the classes found ({cap_text(g)})"
    return Claim("alpha_half", "Rosenberg–Stenger", "α ≥ α₀/2 for every class", REF_ROSENBERG_STENGER,
                 alpha_deg(t) / 2, alpha_deg(w), holds, "none stated", True, "deg", note, True,
                 status=status, t0=t, witness=w, details={"equality": sign == 0})


def _alpha_over_c(t: Triple, p: Partition, g: ClassGraph) -> Claim:
    w = g.triples[smallest_class(g)]
    a0 = alpha_deg(t)
    value, observed = a0 / C_TRISECTION, alpha_deg(w)
    if t == (1, 1, 1):
        sign, is_exact = compare_trisection_equilateral(w), True
        note = "exact (equilateral: α₀/c = arctan(√3/11), 121·D ≥ 3·s²)"
    else:
        rel = (observed - value) / value
        sign = 1 if rel > MARGIN else -1 if rel < -MARGIN else None
        is_exact = False
        note = f"floating point: decided when |α_min/(α₀/c) − 1| > {MARGIN:g}"
    if sign is None:
        status, holds = CLOSE, None
    elif sign < 0:
        status, holds = FAILS, False
    else:
        status, holds = (HOLDS, True) if g.finite else (SO_FAR, True)
    if not g.finite:
        note += f"; over the classes found ({cap_text(g)})"
    return Claim("alpha_over_c", "Trisection bound", "α ≥ α₀/c, c = (π/3)/arctan(√3/11) ≈ 6.7052",
                 REF_TRISECTION_BOUND, value, observed, holds, "none stated", True, "deg", note, is_exact,
                 status=status, t0=t, witness=w,
                 details={"c": C_TRISECTION, "margin": None if is_exact else MARGIN,
                          "equality": sign == 0})


def _infinite(t: Triple, p: Partition, g: ClassGraph) -> Claim:
    exc = trisection_exception()
    member = t in exc
    if member:
        claim, value = f"the exception: finitely many ({len(exc)}) classes", len(exc)
        if g.finite:
            status, holds = (HOLDS, True) if g.K == len(exc) else (FAILS, False)
            note = f"the graph closed with {g.K:,} classes"
        else:
            status, holds, note = FAILS, False, f"the graph did not close: {cap_text(g)}"
    else:
        claim, value = "infinitely many classes (not 1 : √2 : √3 or its graph)", "infinite"
        if g.finite:
            status, holds, note = FAILS, False, f"the graph closed with {g.K:,} classes"
        else:
            status, holds = SO_FAR, True
            note = f"{cap_text(g)}; infinitude is not decided by a finite search"
    return Claim("infinite_classes", "Trisection: infinitely many classes", claim, REF_TRISECTION_INFINITE,
                 value, g.K, holds, "none stated", True, "classes", note, True,
                 status=status, t0=t, details={"finite": g.finite, "cap": g.cap, "exception": member,
                                                "complete_depth": g.complete_depth})


def _degenerate(t: Triple, p: Partition, g: ClassGraph) -> Claim:
    L = g.complete_depth if not g.finite else max(g.depth)
    idx = smallest_per_level(g, L)
    tr = g.triples
    wit = [tr[i] for i in idx]
    per = [alpha_deg(x) for x in wit]
    # falling: the last level's smallest angle below every earlier level's (exact)
    falling = L > 0 and all(compare_alpha(wit[-1], x) < 0 for x in wit[:-1])
    strictly = L > 0 and all(compare_alpha(y, x) < 0 for x, y in zip(wit, wit[1:]))
    if falling:
        status, holds = SO_FAR, True
        note = f"still falling at level {L}: below every earlier level's smallest angle"
    else:
        status, holds = UNDECIDED, None
        note = f"not falling at level {L} (the limit is not decided by {L} levels)"
    return Claim("degenerate", f"{p.label}: degenerate", "the smallest angle per level tends to 0",
                 REF_NSECTION, 0.0, per[-1], holds, "n ≥ 4", True, "deg", note, True,
                 status=status, t0=t, witness=wit[-1],
                 details={"levels": L, "smallest_by_level_deg": per,
                          "witness_by_level": [list(x) for x in wit],
                          "strictly_decreasing": strictly, "falling": falling})


_EVALUATORS = {"finite_classes": _finite, "alpha_half": _alpha_half, "alpha_over_c": _alpha_over_c,
               "infinite_classes": _infinite, "degenerate": _degenerate}
