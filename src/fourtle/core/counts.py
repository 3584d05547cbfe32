"""How many triangles of each class the uniformly refined mesh holds at each level (SPEC §3)."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import comb

from .limits import check_level, table_level
from .orbit import Orbit


def _binom(n: int, r: int) -> int:
    """Binomial coefficient with the combinatorial convention: 0 when ``n < 0`` or ``r > n``."""
    if n < 0 or r < 0 or r > n:
        return 0
    return comb(n, r)


def _binomials(n: int, count: int) -> list[int]:
    """``C(n, 0) … C(n, count-1)`` (zeros past ``n``), by the product rule: one small
    multiplication and division each instead of a ``comb`` call each."""
    out = []
    c = 1 if n >= 0 else 0
    for j in range(count):
        out.append(c)
        c = c * (n - j) // (j + 1) if j < n else 0
    return out


def _levels(orbit: Orbit, level: int):
    """Yield the count vector of levels ``0 … level``: classes ``0 … min(level, K-1)``, the
    only ones present up to ``level`` (the others count 0).

    Each class-``j`` triangle gives 2 of class ``j`` and 2 of class ``next(j)``; only classes
    ``0 … m-1`` can be non-zero before step ``m``, which keeps long orbits cheap.
    """
    level = require_level(level)
    K = orbit.K
    W = min(level + 1, K)  # next(j) <= j + 1, or the cycle start when j = K - 1
    nxt = [orbit.next_index(j) for j in range(W)]
    c = [0] * W
    c[0] = 1
    yield c
    for m in range(1, level + 1):
        out = [0] * W
        for j in range(min(m, K)):
            n = c[j]
            if n:
                n2 = n + n
                out[j] += n2
                out[nxt[j]] += n2
        c = out
        yield c


def counts_table(orbit: Orbit, level: int) -> list[list[int]]:
    """Rows ``0 … level``; row ``m`` lists the counts of ``t_0 … t_min(m, K-1)`` (exact)."""
    return [c[: min(m + 1, orbit.K)] for m, c in enumerate(_levels(orbit, level))]


def counts_at(orbit: Orbit, level: int) -> list[int]:
    """Exact counts of all ``K`` classes at one level (zeros for classes not yet present).

    Solved in closed form instead of stepping the recurrence ``level`` times (which costs
    ``min(K, m)·m`` big additions): with ``s`` the start of the final cycle, class ``j < s`` gets
    2 triangles from itself and 2 from ``j - 1`` per step, so it holds ``2^m C(m, j)``; the cycle
    holds the rest, ``T_m = 4^m − Σ_{j<s} 2^m C(m, j)``.  A right fixed point takes all of it; in
    a 2-cycle ``(s, s+1)`` class ``s+1`` gets 2 from each of the two, so it holds ``2·T_{m-1}``.
    Costs about ``min(s, m)`` operations on ``2m``-bit integers.
    """
    m = check_level(level)
    K, s = orbit.K, orbit.cycle_start
    out = [0] * K
    present = min(s, m + 1)
    for j, b in enumerate(_binomials(m, present)):
        out[j] = b << m
    rest = (1 << (2 * m)) - sum(out[:present])
    if K - s == 1:
        out[s] = rest
    else:  # the 2-cycle s ⇄ s + 1
        if m == 0:
            last = 0
        else:
            prev = sum(b << (m - 1) for b in _binomials(m - 1, min(s, m)))
            last = 2 * ((1 << (2 * (m - 1))) - prev)
        out[s + 1] = last
        out[s] = rest - last
    return out


def prop10_applies(orbit: Orbit) -> tuple[bool, str]:
    """Whether Proposition 10's closed form (eq. 4) speaks about this orbit, and why (not)."""
    K = orbit.K
    if orbit.ending_case == 2:
        return False, "eq. (4) assumes a final 2-cycle; this orbit ends in a right class fixed by f"
    if K - 1 < 2:
        return False, f"eq. (4) needs k = K - 1 >= 2 classes after t_0; here K = {K}"
    if not orbit.classes[0].obtuse:
        return False, "eq. (4) assumes an obtuse t_0"
    return True, f"eq. (4) with k = {K - 1}"


def _prop10_row(k: int, m: int, width: int) -> tuple[list, bool]:
    """Entries ``0 … width-1`` of eq. (4) at level ``m`` (``k = K - 1``), and whether every
    entry past ``width`` is 0 (so a row can be kept short without hiding a non-zero value)."""
    p = 1 << m
    lead = min(k - 1, m + 1, width)  # j <= k-2: 2^m C(m, j), zero past j = m
    binoms = _binomials(m, min(k - 1, m + 1))
    out: list = [b << m for b in binoms[:lead]] + [0] * max(0, min(width, k - 1) - lead)
    rest = (1 << (2 * m)) - p * sum(binoms)
    extra = p * _binom(m - 1, k - 2)
    hi2, lo2 = rest + extra, rest - extra
    # eq. (4) halves these; an odd value would mean the printed formula is not an integer count
    last = [Fraction(v, 2) if v % 2 else v // 2 for v in (hi2, lo2)]
    tail = [(k - 1, last[0]), (k, last[1])]
    out += [v for j, v in tail if j < width]
    return out, all(v == 0 for j, v in tail if j >= width)


def prop10_counts(orbit: Orbit, m: int, width: int | None = None) -> list[int]:
    """Counts of ``t_0 … t_k`` at level ``m`` by eq. (4), as printed (for applicable orbits).

    With ``width`` only the first ``width`` entries (the others are 0 up to level ``width - 1``).
    """
    return _prop10_row(orbit.K - 1, m, orbit.K if width is None else min(width, orbit.K))[0]


def limit_fractions(orbit: Orbit) -> list[float]:
    """``lim t_j^(m) / 4^m``: 0 off the final cycle, shared equally by the cycle's classes.

    For a 2-cycle this is Corollary 11 (1/2 each); for a right fixed point the fixed class
    takes everything.
    """
    L = orbit.K - orbit.cycle_start
    return [0.0 if j < orbit.cycle_start else 1.0 / L for j in range(orbit.K)]


@dataclass(frozen=True)
class Counts:
    """Exact per-level class counts and Proposition 10's closed form beside them.

    ``levels`` holds the rows of levels ``0 … limits.table_level(K, level)`` (at most
    ``MAX_TABLE_LEVEL``, fewer for long orbits whose rows are long; row ``m`` has the
    ``min(m + 1, K)`` classes present); ``at_level`` the counts at the requested ``level``
    itself, however high (the same as the last row when the table reaches it).  Counts are
    exact Python ints of any size.  ``prop10`` rows have ``min(K, last table level + 1)``
    entries (eq. (4) gives 0 past them, checked).
    """

    levels: list[list[int]]
    prop10: list[list[int]] | None
    prop10_note: str
    limits: list[float]
    level: int = 0
    at_level: list[int] | None = None
    prop10_at_level: list[int] | None = None
    agrees: tuple[bool, ...] | None = None  # eq. (4) against every row of ``levels``
    agrees_at_level: bool | None = None  # … and against ``at_level``

    @property
    def prop10_agrees(self) -> list[bool] | None:
        return None if self.agrees is None else list(self.agrees)


def _agrees(row: list[int], prop: list, rest_zero: bool) -> bool:
    return rest_zero and row == prop[: len(row)] and not any(prop[len(row):])


def compute_counts(orbit: Orbit, level: int) -> Counts:
    """Counts up to ``level`` (checked against :data:`limits.MAX_COUNT_LEVEL` first)."""
    level = check_level(level)
    shown = table_level(orbit.K, level)
    levels = counts_table(orbit, shown)
    K = orbit.K
    width = min(K, shown + 1)
    at = levels[-1] if shown == level else counts_at(orbit, level)[: min(level + 1, K)]
    ok, note = prop10_applies(orbit)
    if not ok:
        return Counts(levels, None, note, limit_fractions(orbit), level, at)
    prop, agrees = [], []
    for m, row in enumerate(levels):
        p, rest_zero = _prop10_row(K - 1, m, width)
        prop.append(p)
        agrees.append(_agrees(row, p, rest_zero))
    if shown == level:
        p_at, agree_at = prop[-1], agrees[-1]
    else:
        p_at, rest_zero = _prop10_row(K - 1, level, len(at))
        agree_at = _agrees(at, p_at, rest_zero)
    return Counts(levels, prop, note, limit_fractions(orbit), level, at, p_at, tuple(agrees), agree_at)


def require_level(level) -> int:
    """``level`` as a Python int in ``0 … MAX_COUNT_LEVEL``, else a clear error (any size, no work)."""
    return check_level(level)
