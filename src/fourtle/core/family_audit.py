"""The audit of the longest-edge family's published claims over many shapes (``fourtle audit --partition``).

The shapes are the atlas' rational grid of the normalized region (:func:`.atlas.grid_axes`, the
points strictly above the base), the random triangles of the paper's audit
(:func:`.audit.sample_triangles`: uniform, near-degenerate, near-right, exactly on the boundary
curves) and a few named shapes (the equilateral triangle, the 1 : √2 : √3 right triangle and the
two other classes of its trisection graph, the right isosceles triangle).  For each shape the
claims of :mod:`.family_claims` are evaluated exactly on its class graph, capped at
``max_classes`` classes for bisection and 4T-LE (a capped graph's finiteness is "not decided",
never silent) and at ``levels`` levels for trisection and n-section (their graphs are infinite:
a bound over the classes found "holds so far").

Per claim the report gives how many shapes were checked and how many hold (so far), fail, are not
decided or too close to call, and the worst cases found with the numbers that decide them (the
exact squared edges of the shape and of the class the observed value is of).  For n-section
(n ≥ 4) it also gives, per level, the smallest angle over all the shapes: the degeneracy seen.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from . import family_claims as fc
from .errors import ComputationCancelled, InvalidInputError
from .limits import _short, check_int
from .partition import Partition, Triple, get, reduce_sorted

# the defaults and bounds `fourtle audit --help` quotes (core.limits: no numpy there)
from .limits import FAMILY_AUDIT_DEFAULT_GRID as DEFAULT_GRID  # noqa: E402
from .limits import FAMILY_AUDIT_DEFAULT_LEVELS as DEFAULT_LEVELS  # noqa: E402
from .limits import FAMILY_AUDIT_DEFAULT_SAMPLES as DEFAULT_SAMPLES  # noqa: E402
from .limits import FAMILY_AUDIT_MAX_GRID as MAX_GRID  # noqa: E402
from .limits import FAMILY_AUDIT_MAX_LEVELS as MAX_LEVELS  # noqa: E402
from .limits import FAMILY_AUDIT_MAX_SAMPLES as MAX_SAMPLES  # noqa: E402
#: worst cases reported per claim
WORST = 3

SPECIAL: tuple[tuple[str, Triple], ...] = (
    ("equilateral", (1, 1, 1)),
    ("1:√2:√3 right", (3, 2, 1)),
    ("1:√2:√3 graph, (6, 3, 1)", (6, 3, 1)),
    ("1:√2:√3 graph, (9, 3, 2)", (9, 3, 2)),
    ("right isosceles", (2, 1, 1)),
)

ProgressFn = Callable[[float], None]
CancelFn = Callable[[], bool]


@dataclass(frozen=True)
class Shape:
    """One audited shape: where it comes from and its exact class."""

    source: str  # "grid", "random:<kind>" or "special:<name>"
    t0: Triple
    apex: tuple[float, float]  # the normalized apex (x ≤ 1/2), rounded floats (t0 is exact)

    def to_json(self) -> dict[str, Any]:
        return {"source": self.source, "t0": list(self.t0), "apex": list(self.apex)}


@dataclass(frozen=True)
class ShapeResult:
    shape: Shape
    classes: int
    finite: bool
    cap: str  # what the search stopped at ("" when it closed)
    claims: dict[str, fc.Claim]

    def to_json(self) -> dict[str, Any]:
        d = self.shape.to_json()
        d.update({"classes": self.classes, "finite": self.finite, "cap": self.cap,
                  "claims": {k: _claim_row(c) for k, c in self.claims.items()}})
        return d


def _claim_row(c: fc.Claim) -> dict[str, Any]:
    """What decides one claim for one shape, JSON-ready (the numbers a 'holds' is recomputed from)."""
    d: dict[str, Any] = {"status": c.status, "value": c.value, "observed": c.observed, "exact": c.exact,
                         "witness": None if c.witness is None else list(c.witness)}
    for k in ("margin", "equality", "smallest_by_level_deg", "witness_by_level", "levels", "falling",
              "strictly_decreasing", "exception"):
        if k in c.details:
            d[k] = c.details[k]
    return d


@dataclass(frozen=True)
class ClaimSummary:
    key: str
    title: str
    claim: str
    ref: str
    unit: str
    checked: int
    by_status: dict[str, int]
    worst: tuple[int, ...]  # indices into the report's results, worst first

    def to_json(self, results: list[ShapeResult]) -> dict[str, Any]:
        return {"title": self.title, "claim": self.claim, "ref": self.ref, "unit": self.unit,
                "checked": self.checked, **{_status_key(s): n for s, n in self.by_status.items()},
                "worst": [{"index": i, **results[i].shape.to_json(), "classes": results[i].classes,
                           "cap": results[i].cap, **_claim_row(results[i].claims[self.key])}
                          for i in self.worst]}


def _status_key(s: str) -> str:
    return s.replace(" ", "_")


@dataclass(frozen=True)
class FamilyAuditReport:
    partition: Partition
    grid: int
    samples: int
    seed: int
    max_classes: int
    levels: int | None
    sources: dict[str, int]
    results: list[ShapeResult]
    claims: dict[str, ClaimSummary]
    by_level: list[dict[str, Any]]  # n-section: per level, the smallest angle over the shapes
    note: str
    seconds: float = field(compare=False)

    def to_json(self) -> dict[str, Any]:
        return {
            "partition": self.partition.key,
            "label": self.partition.label,
            "shapes": {**self.sources, "total": len(self.results)},
            "grid": self.grid, "samples": self.samples, "seed": self.seed,
            "cap": {"max_classes": self.max_classes, "levels": self.levels},
            "note": self.note,
            "claims": {k: s.to_json(self.results) for k, s in self.claims.items()},
            "smallest_angle_by_level": self.by_level,
            "results": [r.to_json() for r in self.results],
        }


# ====================================================================== shapes
def grid_shapes(resolution: int) -> list[Shape]:
    """The atlas grid's points strictly inside the shape region (y > 0), as exact classes."""
    from .atlas import grid_axes

    X, Y, L = grid_axes(resolution)
    out = []
    for y in (int(v) for v in Y):
        if y <= 0:
            continue
        for x in (int(v) for v in X):
            if (L - x) ** 2 + y * y > L * L:
                continue
            t = reduce_sorted(L * L, (L - x) ** 2 + y * y, x * x + y * y)
            out.append(Shape("grid", t, (x / L, y / L)))
    return out


def random_shapes(n: int, seed: int) -> list[Shape]:
    """The paper audit's random triangles (:func:`.audit.sample_triangles`) for ``seed``."""
    from .audit import KIND_FRACTIONS, sample_triangles

    if n == 0:
        return []
    s = sample_triangles(n, seed)
    out = []
    for i in range(len(s)):
        t = reduce_sorted(*s.triple(i))
        out.append(Shape(f"random:{KIND_FRACTIONS[int(s.kind[i])][0]}", t, apex(t)))
    return out


def apex(t: Triple) -> tuple[float, float]:
    from .exact import normalized_apex

    return normalized_apex(t)


def special_shapes() -> list[Shape]:
    return [Shape(f"special:{name}", reduce_sorted(*t), apex(reduce_sorted(*t))) for name, t in SPECIAL]


# ====================================================================== the audit
def _check(n, name: str, lo: int, hi: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InvalidInputError(f"{name} must be a whole number, got {_short(n)}.")
    return check_int(int(n), name, lo, hi)


def default_levels(partition: Partition | str) -> int | None:
    p = get(partition)
    if p.key == "trisection":
        return DEFAULT_LEVELS["trisection"]
    if p.key.startswith("nsection:"):
        return DEFAULT_LEVELS["nsection"]
    return None


def run_family_audit(partition: Partition | str, *, grid: int = DEFAULT_GRID, samples: int = DEFAULT_SAMPLES,
                     seed: int = 0, max_classes: int = fc.DEFAULT_MAX_CLASSES, levels: int | None = None,
                     progress: ProgressFn | None = None, cancel: CancelFn | None = None) -> FamilyAuditReport:
    """Every claim on ``partition`` over the grid, ``samples`` random shapes and the named shapes.

    ``levels`` caps the levels searched for trisection and n-section (default
    :data:`DEFAULT_LEVELS`); ``max_classes`` caps every search.  Deterministic for its arguments.
    """
    t_start = time.perf_counter()
    p = get(partition)
    grid = _check(grid, "The grid resolution", 2, MAX_GRID)
    samples = _check(samples, "The number of random shapes", 0, MAX_SAMPLES)
    seed = _check(seed, "The seed", 0, 2**63 - 1)
    max_classes = _check(max_classes, "max_classes", 1, 10**7)
    if levels is None:
        levels = default_levels(p)
    elif default_levels(p) is None:
        levels = None  # bisection, 4T-LE, 7T-LE: finite partitions are capped by classes only
    else:
        levels = _check(levels, "The number of levels", 1, MAX_LEVELS)
    keys = fc.claim_keys(p)
    # no claim (7T-LE): no shape to search
    shapes = grid_shapes(grid) + random_shapes(samples, seed) + special_shapes() if keys else []
    sources: dict[str, int] = {"grid": 0, "random": 0, "special": 0}
    for s in shapes:
        sources[s.source.split(":")[0]] += 1
    results: list[ShapeResult] = []
    for i, s in enumerate(shapes):
        if cancel is not None and cancel():
            raise ComputationCancelled("The computation was cancelled.")
        cs = fc.evaluate(s.t0, p, max_classes=max_classes, levels=levels, cancel=cancel)
        g = cs.graph
        results.append(ShapeResult(s, g.K, g.finite, fc.cap_text(g), cs.claims))
        if progress is not None and (i & 15) == 15:
            progress((i + 1) / len(shapes))
    summaries: dict[str, ClaimSummary] = {}
    for key in keys:
        rows = [(i, r.claims[key]) for i, r in enumerate(results)]
        by_status = {st: sum(1 for _, c in rows if c.status == st) for st in fc.STATUSES}
        worst = tuple(i for i, _ in sorted(rows, key=lambda ic: _badness(key, results[ic[0]], ic[1]))[:WORST])
        c0 = rows[0][1]
        summaries[key] = ClaimSummary(key, c0.title, fc.CLAIM_TEXT[key], c0.ref, c0.unit, len(rows), by_status, worst)
    by_level = _by_level(results) if "degenerate" in keys else []
    note = "" if keys else (f"no published claim on {p.label}'s classes is audited "
                            "(Márquez et al. 2008 compare its self-improvement with 4T-LE's)")
    if progress is not None:
        progress(1.0)
    return FamilyAuditReport(p, grid, samples, seed, max_classes, levels, sources, results, summaries,
                             by_level, note, time.perf_counter() - t_start)


_RANK = {fc.FAILS: 0, fc.UNDECIDED: 1, fc.CLOSE: 1, fc.SO_FAR: 2, fc.HOLDS: 2}


def _badness(key: str, r: ShapeResult, c: fc.Claim):
    """Sort key: failures first, then undecided, then the closest to failing (deterministic)."""
    rank = _RANK[c.status]
    if key in ("alpha_half", "alpha_over_c"):
        closeness = c.observed / c.value if c.value > 0 else math.inf  # ≥ 1 when it holds
    elif key == "finite_classes":
        closeness = -r.classes  # the most classes
    elif key == "infinite_classes":
        closeness = r.classes if not c.details.get("exception") else math.inf
    else:  # degenerate: the slowest fall, α_L / α₀
        per = c.details["smallest_by_level_deg"]
        closeness = -per[-1] / per[0]
    return (rank, closeness, r.shape.t0)


def _by_level(results: list[ShapeResult]) -> list[dict[str, Any]]:
    """Per level: the smallest angle over all shapes (deg), the largest ratio α_level / α₀, and
    how many shapes' smallest angle at that level is below every earlier level's."""
    rows: list[dict[str, Any]] = []
    per = [r.claims["degenerate"].details for r in results]
    top = min(d["levels"] for d in per)
    for lev in range(top + 1):
        angles = [d["smallest_by_level_deg"][lev] for d in per]
        ratios = [d["smallest_by_level_deg"][lev] / d["smallest_by_level_deg"][0] for d in per]
        falling = sum(1 for d in per if lev > 0 and all(
            fc.compare_alpha(tuple(d["witness_by_level"][lev]), tuple(w)) < 0 for w in d["witness_by_level"][:lev]))
        rows.append({"level": lev, "min_deg": min(angles), "max_ratio_to_alpha0": max(ratios),
                     "shapes_falling": falling})
    return rows
