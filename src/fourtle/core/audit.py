"""The audit: every published claim of SPEC §4 tested on many random triangles.

Triangles are sampled deterministically from a seed: uniformly over the normalized region, near
the degenerate edge and corner, near the right-angle circle, and exactly on the boundary curves
(right and isosceles shapes given by integer squared edges).  Every claim is evaluated for all of
them by the vectorized engine of :mod:`fourtle.core.atlas`; every counterexample reported is then
re-checked by the scalar exact core (:func:`fourtle.core.orbit.compute_orbit` and
:func:`fourtle.core.bounds.evaluate`), and a random subset of all samples is cross-checked the same
way, so a disagreement between the two implementations would show in the report.

Sampled apexes have coordinates ``X / 2**29``: floats that are exactly the rationals used, so the
vertices printed for a counterexample reproduce it exactly when typed back in.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from . import bounds as _bounds
from . import exact
from .atlas import CLAIM_KEYS, CancelFn, ProgressFn, evaluate_triples
from .errors import InvalidInputError
from . import limits
from .limits import _short, check_int
from .orbit import compute_orbit
from .triangle import Triangle

SCALE_BITS = 29  # apex coordinates X / 2**29: squared edges stay below 2**59 (int64 iteration)
# quoted by `fourtle audit --help` (core.limits: no numpy there)
from .limits import AUDIT_DEFAULT_MAX_CLASSES as DEFAULT_MAX_CLASSES  # noqa: E402
from .limits import AUDIT_MAX_SAMPLES as MAX_SAMPLES  # noqa: E402
KIND_FRACTIONS = (("uniform", 0.70), ("near_degenerate", 0.15), ("near_right", 0.10), ("boundary", 0.05))
KIND_TEXT = {
    "uniform": "uniform over the normalized region",
    "near_degenerate": "near-degenerate: apex near the base (y down to 1e-7) or near the corner z = 0",
    "near_right": "within 1e-9 … 1e-2 of the right-angle circle |z - 1/2| = 1/2, both sides",
    "boundary": "exactly right (a = b + c) or isosceles (a = b or b = c), from integer squared edges",
}


@dataclass(frozen=True)
class Samples:
    """Sorted integer squared edges of the sampled triangles and how each was drawn."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    kind: np.ndarray  # index into KIND_FRACTIONS
    apex: np.ndarray  # (n, 2) exact dyadic apex, NaN for boundary samples given by squared edges

    def __len__(self) -> int:
        return int(self.a.size)

    def triple(self, i: int) -> exact.Triple:
        return (int(self.a[i]), int(self.b[i]), int(self.c[i]))

    def vertices(self, i: int) -> tuple[list[list[float]], bool]:
        """Vertices of sample ``i`` and whether they are exactly the sampled triangle."""
        x, y = self.apex[i]
        if math.isfinite(x):
            return [[0.0, 0.0], [1.0, 0.0], [float(x), float(y)]], True
        t = Triangle.from_squared_edges(*self.triple(i))
        return [list(p) for p in t.vertices], False


def _counts(n: int) -> list[int]:
    out = [int(round(n * f)) for _, f in KIND_FRACTIONS[1:]]
    return [n - sum(out)] + out


def sample_triangles(n: int, seed: int) -> Samples:
    """``n`` triangles drawn deterministically from ``seed`` (see ``KIND_TEXT`` for the mix)."""
    rng = np.random.default_rng(seed)
    L = 1 << SCALE_BITS
    n_uni, n_deg, n_right, n_bd = _counts(n)
    parts: list[tuple[np.ndarray, np.ndarray]] = []  # (X, Y) apex integers

    def keep(X, Y):
        X = np.asarray(X, np.int64)
        Y = np.asarray(Y, np.int64)
        ok = (Y > 0) & (X > 0) & (2 * X <= L) & ((L - X) ** 2 + Y**2 <= L * L)
        return X[ok], Y[ok]

    def draw(gen, count):
        xs, ys = [np.empty(0, np.int64)], [np.empty(0, np.int64)]  # a kind may get no samples
        got = 0
        while got < count:
            X, Y = keep(*gen(2 * (count - got) + 16))
            xs.append(X), ys.append(Y)
            got += X.size
        return np.concatenate(xs)[:count], np.concatenate(ys)[:count]

    ymax = int(L * math.sqrt(3) / 2) + 1
    parts.append(draw(lambda m: (rng.integers(0, L // 2 + 1, m), rng.integers(1, ymax + 1, m)), n_uni))

    def degenerate(m):
        half = m // 2
        # flat: apex close to the base anywhere along it
        x1 = rng.uniform(0.0, 0.5, half)
        y1 = 10.0 ** rng.uniform(-7.0, -2.0, half)
        # corner: apex close to z = 0, where K grows like 1/|z|
        rho = 10.0 ** rng.uniform(-4.0, -1.0, m - half)
        th = rng.uniform(0.0, math.pi / 2, m - half)
        x = np.concatenate([x1, rho * np.cos(th)])
        y = np.concatenate([y1, rho * np.sin(th)])
        return np.round(x * L), np.maximum(1, np.round(y * L))

    parts.append(draw(degenerate, n_deg))

    def near_right(m):
        th = rng.uniform(math.pi / 2, math.pi, m)
        eps = np.where(rng.random(m) < 0.5, -1.0, 1.0) * 10.0 ** rng.uniform(-9.0, -2.0, m)
        r = 0.5 + eps
        return np.round((0.5 + r * np.cos(th)) * L), np.round(r * np.sin(th) * L)

    parts.append(draw(near_right, n_right))
    X = np.concatenate([p[0] for p in parts])
    Y = np.concatenate([p[1] for p in parts])
    a = np.full(X.size, L * L, np.int64)
    b = (L - X) ** 2 + Y**2
    c = X**2 + Y**2

    # exact boundary shapes from integer squared edges: right, |z - 1| = 1 (a = b), Re z = 1/2 (b = c)
    M = 1 << 28
    k = rng.integers(0, 3, n_bd)
    u = rng.integers(1, M, n_bd)
    v = rng.integers(1, M, n_bd)
    hi, lo = np.maximum(u, v), np.minimum(u, v)
    ba = np.where(k == 0, hi + lo, np.where(k == 1, hi, np.maximum(lo, 1)))
    bb = np.where(k == 0, hi, np.where(k == 1, hi, 0))
    bc = np.where(k == 0, lo, np.where(k == 1, lo, 0))
    sym = k == 2  # b = c = s, s <= a < 4s
    s = lo[sym]
    ba[sym] = s + (hi[sym] % (3 * s))
    bb[sym], bc[sym] = s, s
    a = np.concatenate([a, ba.astype(np.int64)])
    b = np.concatenate([b, bb.astype(np.int64)])
    c = np.concatenate([c, bc.astype(np.int64)])
    kind = np.repeat(np.arange(4, dtype=np.int8), [n_uni, n_deg, n_right, n_bd])
    apex = np.full((a.size, 2), np.nan)
    apex[: X.size, 0] = X / L
    apex[: X.size, 1] = Y / L
    for arr in (a, b, c, kind, apex):
        arr.flags.writeable = False
    return Samples(a, b, c, kind, apex)


@dataclass(frozen=True)
class Counterexample:
    """One triangle for which a claim fails, confirmed (or not) by the scalar exact core."""

    index: int
    kind: str
    vertices: list[list[float]]
    vertices_exact: bool  # the vertices are exactly the triangle tested (else rounded floats)
    squared_edges: exact.Triple
    angles_deg: list[float]
    K: int
    value: Any  # the paper's formula (exact core)
    observed: Any  # the exact quantity (exact core)
    severity: float
    hypothesis_met: bool
    confirmed: bool  # the exact core says the claim fails for this triangle too

    def to_json(self) -> dict[str, Any]:
        return {
            "vertices": self.vertices,
            "angles_deg": self.angles_deg,
            "squared_edges": list(self.squared_edges),
            "vertices_exact": self.vertices_exact,
            "kind": self.kind,
            "K": self.K,
            "value": self.value,
            "observed": self.observed,
            "severity": self.severity,
            "hypothesis_met": self.hypothesis_met,
            "confirmed": self.confirmed,
        }


@dataclass(frozen=True)
class ClaimReport:
    key: str
    title: str
    ref: str
    hypothesis: str
    unit: str  # of severity: classes or degrees
    tested: int
    hypothesis_met: int
    violations: int  # among triangles meeting the hypothesis
    violations_any: int  # regardless of the hypothesis
    counterexample: Counterexample | None  # worst violation with the hypothesis met
    counterexample_any: Counterexample | None  # worst violation regardless of the hypothesis
    confirmed: int  # violations re-checked by the exact core that it confirmed …
    checked: int  # … out of this many re-checked
    crosscheck_disagreements: int  # samples of the random subset where the two engines differ
    by_kind: dict[str, int] = field(default_factory=dict)  # violations (hyp. met) per sample kind
    extra: dict[str, Any] = field(default_factory=dict)  # claim-specific counts, see run_audit

    def to_json(self) -> dict[str, Any]:
        return {
            "tested": self.tested,
            "hypothesis_met": self.hypothesis_met,
            "violations": self.violations,
            "counterexample": None if self.counterexample is None else self.counterexample.to_json(),
            "violations_regardless_of_hypothesis": self.violations_any,
            "counterexample_regardless_of_hypothesis":
                None if self.counterexample_any is None else self.counterexample_any.to_json(),
            "violations_by_kind": self.by_kind,
            "confirmed_by_exact_core": self.confirmed,
            "rechecked_by_exact_core": self.checked,
            "crosscheck_disagreements": self.crosscheck_disagreements,
            **self.extra,
            "title": self.title,
            "ref": self.ref,
            "hypothesis": self.hypothesis,
            "severity_unit": self.unit,
        }


@dataclass(frozen=True)
class AuditReport:
    samples: int
    seed: int
    kinds: dict[str, int]
    capped: int  # orbits longer than max_classes: not tested
    max_classes: int
    crosscheck: int  # samples re-evaluated in full by the exact core
    claims: dict[str, ClaimReport]
    seconds: float

    def to_json(self) -> dict[str, Any]:
        return {"claims": {k: r.to_json() for k, r in self.claims.items()}}


_CLAIM_INFO: dict[str, tuple[str, str, str, str]] = {}


def _claim_info() -> dict[str, tuple[str, str, str, str]]:
    """``key -> (title, ref, hypothesis, unit)`` read from the exact core on one triangle."""
    if not _CLAIM_INFO:
        bd = _bounds.evaluate(compute_orbit((5, 2, 1)))
        for k in CLAIM_KEYS:
            unit = "classes" if bd[k].unit == "classes" else "deg" if bd[k].unit == "deg" else "deg (β drop)"
            _CLAIM_INFO[k] = (bd[k].title, bd[k].ref, bd[k].hypothesis, unit)
    return _CLAIM_INFO


@lru_cache(maxsize=1)
def _preset_failures() -> dict[str, list[str]]:
    """``claim -> [names of the paper's T1–T4 for which it fails with its hypothesis met]``."""
    from .presets import preset

    out: dict[str, list[str]] = {}
    for name in ("T1", "T2", "T3", "T4"):
        bd = _bounds.evaluate(compute_orbit(preset(name).squared_edges))
        for k in CLAIM_KEYS:
            if not bd[k].holds and bd[k].hypothesis_met:
                out.setdefault(k, []).append(name)
    return out


def _exact_bounds(t: exact.Triple, max_classes: int):
    o = compute_orbit(t, max_classes=max(max_classes, 1) * 4 + 10)
    return o, _bounds.evaluate(o)


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _counterexample(samples: Samples, i: int, key: str, severity: float, max_classes: int) -> Counterexample:
    t = samples.triple(i)
    o, bd = _exact_bounds(t, max_classes)
    verts, vexact = samples.vertices(i)
    g, b, a = (math.degrees(x) for x in exact.angles(exact.sort_desc(*t)))
    return Counterexample(
        int(i), KIND_FRACTIONS[int(samples.kind[i])][0], verts, vexact, exact.reduce_triple(t), [g, b, a],
        o.K, _jsonable(bd[key].value), _jsonable(bd[key].observed), float(severity),
        bool(bd[key].hypothesis_met), not bd[key].holds)


def _check(n: int, name: str, lo: int, hi: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InvalidInputError(f"{name} must be a whole number, got {_short(n)}.")
    return check_int(int(n), name, lo, hi)  # never formats a huge number in full


#: samples evaluated at once: the engine's full output (about 800 B a sample) exists for one
#: chunk only; of every sample the audit keeps what it reports (:data:`KEPT_BYTES_PER_SAMPLE`)
AUDIT_CHUNK = 250_000
#: bytes kept per sample: the sample (41 B), K, capped, holds and hypothesis of every claim, a
#: severity and the robust-to-rounding flags; the counterexample search reads only these
KEPT_BYTES_PER_SAMPLE = 41 + 8 + 1 + 10 * len(CLAIM_KEYS) + 2
#: peak bytes of one chunk's evaluation per sample (measured ≈ 800 B with ``tracemalloc``)
CHUNK_BYTES_PER_SAMPLE = 1200


def estimate_bytes(n: int) -> int:
    """Peak memory of :func:`run_audit` for ``n`` samples (an upper estimate)."""
    return KEPT_BYTES_PER_SAMPLE * n + CHUNK_BYTES_PER_SAMPLE * min(n, AUDIT_CHUNK)


def _evaluate_in_chunks(s: Samples, max_classes: int, cancel, progress) -> dict[str, np.ndarray]:
    """What the audit reads of :func:`evaluate_triples`, chunk by chunk: bounded memory for the
    10 million samples allowed (one pass over them all kept every claim's values: 8 GB)."""
    n = len(s)
    out: dict[str, np.ndarray] = {"capped": np.zeros(n, bool), "K": np.zeros(n, np.int64)}
    for key in CLAIM_KEYS:
        out[f"holds:{key}"] = np.zeros(n, bool)
        out[f"hyp:{key}"] = np.zeros(n, bool)
        out[f"severity:{key}"] = np.zeros(n, np.float64)
    for key in ("ri_bound", "improved_bound"):
        out[f"robust:{key}"] = np.zeros(n, bool)
    for lo in range(0, n, AUDIT_CHUNK):
        hi = min(n, lo + AUDIT_CHUNK)
        a, b, c = s.a[lo:hi], s.b[lo:hi], s.c[lo:hi]
        r = evaluate_triples(a, b, c, max_classes=max_classes, cancel=cancel)
        out["capped"][lo:hi] = r["capped"]
        out["K"][lo:hi] = r["K"]
        for key in CLAIM_KEYS:
            for name in ("holds", "hyp", "severity"):
                out[f"{name}:{key}"][lo:hi] = r[f"{name}:{key}"]
        # decided in floating point: a violation is robust when the formula's value is far from
        # the integer where the claim would flip (eq. (1): w > K - 2; eq. (2): v >= K - 2)
        K = r["K"]
        v = r["formula:ri_bound"]
        out["robust:ri_bound"][lo:hi] = v <= K - 2 - 1e-6
        v = r["formula:improved_bound"]
        out["robust:improved_bound"][lo:hi] = (a <= b + c) | (v < K - 2 - 1e-6)  # acute, right: exact
        del r
        if progress is not None:
            progress(0.5 * hi / n)
    for key in ("ri_bound", "improved_bound"):
        fail_h = ~out["capped"] & ~out[f"holds:{key}"] & out[f"hyp:{key}"]
        out[f"robust:{key}"] &= fail_h
    return out


def run_audit(samples: int = 10_000, seed: int = 0, *, max_classes: int = DEFAULT_MAX_CLASSES,
              confirm: int = 25, crosscheck: int = 1000, progress: ProgressFn | None = None,
              cancel: CancelFn | None = None) -> AuditReport:
    """Evaluate every claim of SPEC §4 on ``samples`` random triangles drawn from ``seed``.

    ``confirm`` failing triangles per claim (the worst first) are re-checked by the exact core,
    and ``crosscheck`` random samples are re-evaluated by it in full; the report says how many
    agree.  Deterministic: the same arguments give the same report.
    """
    t_start = time.perf_counter()
    n = _check(samples, "The number of samples", 1, MAX_SAMPLES)
    seed = _check(seed, "The seed", 0, 2**63 - 1)
    max_classes = _check(max_classes, "max_classes", 1, 10**7)
    confirm = _check(confirm, "confirm", 0, MAX_SAMPLES)
    crosscheck = _check(crosscheck, "crosscheck", 0, MAX_SAMPLES)
    limits.check_memory(estimate_bytes(n), f"An audit of {n:,} triangles")
    s = sample_triangles(n, seed)
    r = _evaluate_in_chunks(s, max_classes, cancel, progress)
    if progress is not None:
        progress(0.5)
    tested_mask = ~r["capped"]
    info = _claim_info()

    # the exact cross-check of a random subset: both engines must agree on every claim
    rng = np.random.default_rng([seed, 1])
    pool = np.flatnonzero(tested_mask)
    sub = np.sort(rng.choice(pool, size=min(crosscheck, pool.size), replace=False)) if pool.size else pool
    disagree = {k: 0 for k in CLAIM_KEYS}
    for i in sub:
        o, bd = _exact_bounds(s.triple(int(i)), max_classes)
        orbit_differs = o.K != r["K"][i]
        for k in CLAIM_KEYS:
            if orbit_differs or bd[k].holds != r[f"holds:{k}"][i] or bd[k].hypothesis_met != r[f"hyp:{k}"][i]:
                disagree[k] += 1
    if progress is not None:
        progress(0.8)

    reports: dict[str, ClaimReport] = {}
    kinds = [k for k, _ in KIND_FRACTIONS]
    for key in CLAIM_KEYS:
        holds, hyp = r[f"holds:{key}"], r[f"hyp:{key}"]
        sev = r[f"severity:{key}"]  # kept where the claim fails (0 elsewhere, never looked at)
        fail = tested_mask & ~holds
        fail_h = fail & hyp
        title, ref, hyp_text, unit = info[key]

        def worst(m):
            idx = np.flatnonzero(m)
            if not idx.size:
                return None, idx
            order = idx[np.lexsort((idx, -sev[idx]))]  # by severity, ties by index: deterministic
            return int(order[0]), order

        w_h, order_h = worst(fail_h)
        w_a, order_a = worst(fail)
        ce = None if w_h is None else _counterexample(s, w_h, key, sev[w_h], max_classes)
        ce_a = None if w_a is None else (ce if w_a == w_h else _counterexample(s, w_a, key, sev[w_a], max_classes))
        confirmed = checked = 0
        for i in order_a[:confirm]:
            _, bd = _exact_bounds(s.triple(int(i)), max_classes)
            checked += 1
            confirmed += (not bd[key].holds) and bd[key].hypothesis_met == bool(hyp[i])
        by_kind = {kinds[j]: int(np.count_nonzero(fail_h & (s.kind == j))) for j in range(len(kinds))}
        extra: dict[str, Any] = {}
        if key in ("ri_bound", "improved_bound"):
            extra["violations_robust_to_rounding"] = int(np.count_nonzero(r[f"robust:{key}"]))
        if key == "alpha_max_lower":
            # the paper excuses T2 by the hypothesis of the upper line of eq. (9)
            extra["violations_with_upper_line_hypothesis"] = int(np.count_nonzero(
                fail_h & r["hyp:alpha_max_upper"]))
        extra["fails_for_paper_triangles"] = list(_preset_failures().get(key, []))
        reports[key] = ClaimReport(
            key, title, ref, hyp_text, unit, int(tested_mask.sum()), int((tested_mask & hyp).sum()),
            int(fail_h.sum()), int(fail.sum()), ce, ce_a, confirmed, checked, disagree[key], by_kind, extra)
    if progress is not None:
        progress(1.0)
    kind_counts = {kinds[j]: int(np.count_nonzero(s.kind == j)) for j in range(len(kinds))}
    return AuditReport(n, seed, kind_counts, int(r["capped"].sum()), max_classes, int(sub.size), reports,
                       time.perf_counter() - t_start)
