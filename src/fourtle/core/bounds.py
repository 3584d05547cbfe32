"""Every published claim of SPEC §4, implemented as printed, next to the exact value.

A claim that fails for some triangle is a finding: it is reported, never corrected silently.
Formulas are evaluated in floating point from the exact angles (they involve sines and
arctangents); comparisons between angles of the orbit itself are made exactly on the integer
triples (all classes of an orbit share one area, see :mod:`fourtle.core.exact`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from . import exact
from .orbit import Orbit

HALF_PI = math.pi / 2


@dataclass(frozen=True)
class Bound:
    """One published claim evaluated for one triangle.

    ``value`` is what the paper's formula gives, ``observed`` the exact quantity it speaks about,
    ``holds`` whether the claim is true for this triangle, ``hypothesis_met`` whether the
    triangle satisfies the claim's stated hypothesis (True when none is stated).
    """

    key: str
    title: str
    claim: str
    ref: str
    value: Any
    observed: Any
    holds: bool
    hypothesis: str
    hypothesis_met: bool
    unit: str = ""
    note: str = ""
    exact: bool = True  # whether ``holds`` was decided without rounding

    def to_json(self) -> dict[str, Any]:
        return {
            "value": self.value,
            "observed": self.observed,
            "holds": self.holds,
            "hypothesis_met": self.hypothesis_met,
            "ref": self.ref,
            "claim": self.claim,
            "hypothesis": self.hypothesis,
            "unit": self.unit,
            "note": self.note,
            "exact": self.exact,
        }


@dataclass(frozen=True)
class UpperBoundRun:
    """One pass of the loop of the printed upper-bound algorithm (Theorem 8)."""

    angles: tuple[float, float, float]  # sorted (gamma, beta, alpha), radians
    phi: float
    U_after: int


@dataclass(frozen=True)
class PrintedAlgorithms:
    """Result of the printed algorithms of Theorems 8 and 9, with their trace."""

    U: int | None
    K: int | None
    runs: list[UpperBoundRun] = field(default_factory=list)
    last_angles: tuple[float, float, float] | None = None  # unsorted (gamma, beta, alpha)
    terminated: bool = True


def printed_algorithms_float(gamma: float, beta: float, alpha: float, max_iter: int = 100_000) -> PrintedAlgorithms:
    """Theorems 8 and 9 as printed (SPEC §4), in floating point with angles in radians.

    Kept beside :func:`printed_algorithms_exact` to show what rounding does to the printed steps.
    """
    a, b, g = sorted((alpha, beta, gamma))
    U = 1
    runs: list[UpperBoundRun] = []
    phi = None
    last = (g, b, a)
    while last[0] > HALF_PI:
        if len(runs) >= max_iter:
            return PrintedAlgorithms(None, None, runs, last, terminated=False)
        a, b, g = sorted((last[2], last[1], last[0]))
        sa = math.sin(a)
        phi = math.cos(b) * math.sin(g) / sa if sa > 0 else math.inf
        if not math.isfinite(phi):  # sin α below float precision: the printed steps have no value
            return PrintedAlgorithms(None, None, runs, last, terminated=False)
        U += math.ceil(phi) - 1
        runs.append(UpperBoundRun((g, b, a), phi, U))
        h = math.sin(b)
        up, down = math.ceil(phi) - phi, phi - math.floor(phi)
        scale = math.sin(a) / math.sin(g)
        x, y = max(up, down) * scale, min(up, down) * scale
        na = math.atan2(h, x)  # arctan(h/x); pi/2 when x = 0
        nb = math.atan2(h, y)  # arctan(h/y); pi/2 when y = 0
        last = (math.pi - na - nb, nb, na)
    U += 1
    g_l, b_l, _ = last
    if g_l >= b_l:
        K = U - 1 if g_l == HALF_PI else U
    else:
        delta = 1 if phi is not None and phi - math.floor(phi) <= 0.5 else 0
        K = U - delta
    return PrintedAlgorithms(U, K, runs, last)


def printed_algorithms_exact(t0: exact.Triple, max_iter: int = 100_000) -> PrintedAlgorithms:
    """Theorems 8 and 9 as printed, evaluated exactly on integer squared edges.

    With ``a >= b >= c`` the squared edges of the current triangle, ``phi = cos β sin γ / sin α
    = (a + c - b) / (2c)`` is rational, and the run's last triangle (height ``h = sin β``, base
    pieces ``x, y`` times the shortest edge) has squared edges ``4c²(x+y)²`` (opposite γ),
    ``D + 4c²x²`` (opposite β) and ``D + 4c²y²`` (opposite α), scaled by ``4c``, with
    ``D = 16·Area²``.  So every comparison of the printed algorithm (``γ > π/2``, ``γ ≥ β``,
    ``γ = π/2``, the fractional part of φ) is decided without rounding.
    """
    from fractions import Fraction

    cur = exact.sort_desc(*t0)
    U = 1
    runs: list[UpperBoundRun] = []
    phi: Fraction | None = None
    last: tuple[int, int, int] | None = None  # squared edges opposite (gamma, beta, alpha), unsorted
    degenerate = False
    while exact.is_obtuse(cur):
        if len(runs) >= max_iter:
            return PrintedAlgorithms(None, None, runs, None, terminated=False)
        a, b, c = cur
        phi = Fraction(a + c - b, 2 * c)
        ce, fl = math.ceil(phi), math.floor(phi)
        U += ce - 1
        runs.append(UpperBoundRun(exact.angles(cur), exact.ratio(phi.numerator, phi.denominator), U))
        up, down = ce - phi, phi - fl
        x, y = max(up, down), min(up, down)
        if x == 0:  # phi an integer: arctan(h/0) = pi/2 twice, gamma = 0, the loop ends
            degenerate = True
            break
        d = exact.area16(a, b, c)
        vals = [4 * c * c * (x + y) ** 2, d + 4 * c * c * x * x, d + 4 * c * c * y * y]
        ints = exact.integer_scale(vals)
        g = math.gcd(*ints)
        last = (ints[0] // g, ints[1] // g, ints[2] // g)
        cur = exact.sort_desc(*last)
    U += 1
    if last is None and not degenerate:  # t0 not obtuse: its sorted angles, gamma >= beta
        K = U - 1 if exact.is_right(cur) else U
        return PrintedAlgorithms(U, K, runs, exact.angles(cur))
    if not degenerate and last[0] >= last[1]:  # gamma >= beta
        K = U - 1 if last[0] == last[1] + last[2] else U
    else:
        K = U - (1 if phi - math.floor(phi) <= Fraction(1, 2) else 0)
    if degenerate:
        last_angles = (0.0, HALF_PI, HALF_PI)
    else:
        last_angles = exact.angles(last)  # each from the integers: a tiny one keeps its precision
    return PrintedAlgorithms(U, K, runs, last_angles)


def _deg(x: float) -> float:
    return math.degrees(x)


def _over_alpha0(num: float, alpha0: float, t0: exact.Triple) -> Fraction:
    """``num / α₀`` as a rational, for the RI and improved bounds, at any size.

    When the float quotient is finite it is used as is (what the printed formula gives in
    floating point).  Past the float range, or when α₀ is below the normal floats, the quotient
    is formed exactly: from the floats when α₀ is normal, else from ``tan α₀ = √D / s``
    (``s = a + b - c``), which equals α₀ to far more than float precision when α₀ < 1e-300.
    """
    if alpha0 >= sys.float_info.min:
        q = num / alpha0
        if math.isfinite(q):
            return Fraction(q)
        return Fraction(num) / Fraction(alpha0)
    a, b, c = t0
    d = exact.area16(a, b, c)
    k = 64 + max(0, 64 - d.bit_length() // 2)
    sqrt_d = Fraction(math.isqrt(d << (2 * k)), 1 << k)  # √D to 2^-k absolute, ≥ 64 bits
    return Fraction(num) * (a + b - c) / sqrt_d


def evaluate(orbit: Orbit) -> dict[str, Bound]:
    """All claims of SPEC §4 for the orbit's initial triangle, keyed as in SPEC §4.

    Values are the printed formulas in floating point.  Whether a claim holds is decided exactly
    wherever the formula reduces to integers: with ``a >= b >= c`` the squared edges of ``t_0``,
    ``D = 16·Area²`` (shared by the whole orbit) and ``s_i = a_i + b_i - c_i``,
    ``tan α_i = √D / s_i``, ``sin α₀ / sin γ₀ = √(c/a)``, ``sin β₀ = √D / (2√(ac))``.  Only the RI
    and improved bounds compare ratios of angles and stay in floating point.
    """
    cls = orbit.classes
    t = orbit.triples
    K, N = orbit.K, orbit.first_nonobtuse
    t0 = t[0]
    a, b, c = t0
    D = exact.area16(a, b, c)
    g0, b0, a0 = cls[0].angles
    obtuse0, right0 = exact.is_obtuse(t0), exact.is_right(t0)
    out: dict[str, Bound] = {}

    def add(bound: Bound) -> None:
        out[bound.key] = bound

    # eq. (1), Theorem 4 (Rivara–Iribarren)
    ri = math.ceil(_over_alpha0(g0 - math.pi / 3, a0, t0)) + 1  # an exact int of any size
    add(Bound("ri_bound", "RI bound", "K ≤ ⌈(γ₀ − π/3)/α₀⌉ + 1", "eq. (1), Thm 4", ri, K, K <= ri,
              "t₀ obtuse", obtuse0, "classes", exact=False))

    # eq. (2), Theorem 5
    if right0:
        imp, holds, claim = 1, K == 1, "K = 1 (right t₀)"
    elif not obtuse0:
        imp, holds, claim = 2, K == 2, "K = 2 (acute t₀)"
    else:
        imp = math.floor(abs(_over_alpha0(g0 - HALF_PI, a0, t0))) + 2
        holds, claim = K <= imp, "K ≤ ⌊|(γ₀ − π/2)/α₀|⌋ + 2"
    add(Bound("improved_bound", "Improved bound", claim, "eq. (2), Thm 5", imp, K, holds,
              "none (acute, right and obtuse cases)", True, "classes",
              exact=not obtuse0))

    # eq. (3), Lemma 6: cos β₀ sin γ₀ / sin α₀ = (a + c - b) / (2c), rational
    low = -((b - a - c) // (2 * c))  # exact ceiling
    add(Bound("lower_bound", "Lower bound", "⌈cos β₀ sin γ₀ / sin α₀⌉ ≤ K", "eq. (3), Lemma 6", low, K,
              low <= K, "none stated", True, "classes", f"φ₀ = {exact.ratio(a + c - b, 2 * c):.6g}"))

    # Theorems 8 and 9, the printed algorithms evaluated exactly
    alg = printed_algorithms_exact(t0, max_iter=K + 1000)
    note = "" if alg.terminated else "the printed loop did not end; no value"
    add(Bound("quasi_exact_bound", "Quasi-exact bound", "K ≤ U (upper bound algorithm)", "Thm 8", alg.U, K,
              alg.U is not None and K <= alg.U, "none stated", True, "classes", note))
    add(Bound("exact_procedure", "Exact procedure", "K = exact number algorithm", "Thm 9", alg.K, K,
              alg.K == K, "none stated", True, "classes", note))

    # Corollary 12, eq. (9): alpha_MAX, the largest smallest angle, found exactly
    # one orbit has one area, so a larger smallest angle is a smaller a + b − c and a larger middle
    # angle a smaller a + c − b (exact.compare_smallest_angles / compare_middle_angles, for all K at once)
    s_alpha = [x[0] + x[1] - x[2] for x in t]
    s_beta = [x[0] + x[2] - x[1] for x in t]
    i_max = s_alpha.index(min(s_alpha))  # the first largest smallest angle
    amax = cls[i_max].angles[2]
    s_max = t[i_max][0] + t[i_max][1] - t[i_max][2]
    # sin α₀ / (sin γ₀ sin β₀) = 2c/√D: formed from the integers, so no product of small sines
    # underflows (needles) and no quotient overflows
    lb = math.atan(exact.sqrt_ratio(4 * c * c, D))
    # tan(bound) = 2c/√D and tan α_MAX = √D/s_max
    add(Bound("alpha_max_lower", "α_MAX lower bound", "arctan(sin α₀ / (sin γ₀ sin β₀)) ≤ α_MAX",
              "eq. (9), Cor 12", _deg(lb), _deg(amax), 2 * c * s_max <= D, "t₀ obtuse", obtuse0, "deg",
              f"α_MAX is the smallest angle of t_{i_max}"))
    ub = 2 * math.atan(exact.sqrt_ratio(c * c, D))  # sin α₀ / (2 sin γ₀ sin β₀) = c/√D
    # bound = 2 arctan(c/√D); below 90° iff c² < D, then tan(bound) = 2c√D/(D - c²)
    holds = c * c >= D or D - c * c <= 2 * c * s_max
    add(Bound("alpha_max_upper", "α_MAX upper bound", "α_MAX ≤ 2 arctan(sin α₀ / (2 sin γ₀ sin β₀))",
              "eq. (9), Cor 12", _deg(ub), _deg(amax), holds,
              "t₀ obtuse and sin α₀ / sin γ₀ ≤ sin β₀", obtuse0 and 4 * c * c <= D, "deg"))

    # alpha_min, the smallest angle of the whole orbit, found exactly
    i_min = s_alpha.index(max(s_alpha))  # the first smallest smallest angle
    amin = cls[i_min].angles[2]
    add(Bound("alpha_min_half", "Rosenberg–Stenger", "α₀/2 ≤ α_min", "Rosenberg–Stenger (1975)",
              _deg(a0 / 2), _deg(amin), exact.compare_half_smallest(t0, t[i_min]) <= 0, "none stated", True,
              "deg", f"α_min is the smallest angle of t_{i_min}"))

    aN = cls[N].angles[2]
    if exact.compare_half_smallest(t[N], t0) >= 0:  # α_N/2 >= α₀: the claim reads α_min = α₀
        claimed, holds = a0, exact.compare_smallest_angles(t[i_min], t0) == 0
    else:  # the claim reads α_min = α_N/2
        claimed, holds = aN / 2, exact.compare_half_smallest(t[N], t[i_min]) == 0
    add(Bound("alpha_min_cor13", "α_min (Cor 13)", "α_min = min(α₀, α_N/2)", "Cor 13", _deg(claimed),
              _deg(amin), holds, "t₀ obtuse", obtuse0, "deg"))

    # Corollary 14: beta_0 < … < beta_N, decided exactly
    hyp14 = obtuse0 and c < b
    fail = next((i for i, (x, y) in enumerate(zip(s_beta[:N], s_beta[1:N + 1])) if y >= x), None)
    add(Bound("beta_increasing", "β increasing", "β₀ < β₁ < … < β_N", "Cor 14", f"increasing to N = {N}",
              "increasing" if fail is None else f"β_{fail + 1} ≤ β_{fail}", fail is None,
              "α₀ < β₀ < π/2 < γ₀", hyp14))

    # eq. (10), Corollary 15: tan(bound) = √D/(2c), tan β_i = √D/(a_i + c_i - b_i)
    obtuse_idx = [i for i, (x, y, z) in enumerate(t[:N + 1]) if x > y + z]  # exact.is_obtuse, inlined
    i_b = min(obtuse_idx, key=s_beta.__getitem__) if obtuse_idx else 0  # the first largest β
    bmax = cls[i_b].angles[1]
    bu = math.atan(exact.sqrt_ratio(D, 4 * c * c))  # sin β₀ sin γ₀ / sin α₀ = √D/(2c)
    c2 = 2 * c
    holds = all(s_beta[i] >= c2 for i in obtuse_idx)
    add(Bound("beta_upper", "β upper bound", "β_i ≤ arctan(sin β₀ sin γ₀ / sin α₀) for obtuse t_i",
              "eq. (10), Cor 15", _deg(bu), _deg(bmax), holds, "α₀ < β₀ < π/2 < γ₀", hyp14, "deg",
              f"β_MAX over the obtuse t_0 … t_{N - 1}: β of t_{i_b}" if obtuse_idx else
              "t_0 is not obtuse: no β to bound, the claim holds vacuously (exact shows β_0)"))
    return out


KEYS = (
    "ri_bound", "improved_bound", "lower_bound", "quasi_exact_bound", "exact_procedure",
    "alpha_max_lower", "alpha_max_upper", "alpha_min_half", "alpha_min_cor13",
    "beta_increasing", "beta_upper",
)
