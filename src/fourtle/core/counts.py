"""How many triangles of each class the uniformly refined mesh holds at each level (SPEC §3)."""

from __future__ import annotations

import operator
from dataclasses import dataclass
from fractions import Fraction
from math import comb

from .errors import InvalidInputError
from .orbit import Orbit


def _binom(n: int, r: int) -> int:
    """Binomial coefficient with the combinatorial convention: 0 when ``n < 0`` or ``r > n``."""
    if n < 0 or r < 0 or r > n:
        return 0
    return comb(n, r)


def _levels(orbit: Orbit, level: int):
    """Yield the full count vector of levels ``0 … level``.

    Each class-``j`` triangle gives 2 of class ``j`` and 2 of class ``next(j)``; only classes
    ``0 … m-1`` can be non-zero before step ``m``, which keeps long orbits cheap.
    """
    level = require_level(level)
    K = orbit.K
    nxt = [orbit.next_index(j) for j in range(K)]
    c = [0] * K
    c[0] = 1
    yield c
    for m in range(1, level + 1):
        out = [0] * K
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
    """Exact counts of all ``K`` classes at one level (zeros for classes not yet present)."""
    for c in _levels(orbit, level):
        pass
    return c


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


def prop10_counts(orbit: Orbit, m: int) -> list[int]:
    """Counts of ``t_0 … t_k`` at level ``m`` by eq. (4), as printed (for applicable orbits)."""
    k = orbit.K - 1
    p = 2**m
    out = [p * _binom(m, j) for j in range(k - 1)]
    rest = 4**m - p * sum(_binom(m, j) for j in range(k - 1))
    extra = p * _binom(m - 1, k - 2)
    hi2, lo2 = rest + extra, rest - extra
    # eq. (4) halves these; an odd value would mean the printed formula is not an integer count
    out.append(Fraction(hi2, 2) if hi2 % 2 else hi2 // 2)
    out.append(Fraction(lo2, 2) if lo2 % 2 else lo2 // 2)
    return out


def limit_fractions(orbit: Orbit) -> list[float]:
    """``lim t_j^(m) / 4^m``: 0 off the final cycle, shared equally by the cycle's classes.

    For a 2-cycle this is Corollary 11 (1/2 each); for a right fixed point the fixed class
    takes everything.
    """
    L = orbit.K - orbit.cycle_start
    return [0.0 if j < orbit.cycle_start else 1.0 / L for j in range(orbit.K)]


@dataclass(frozen=True)
class Counts:
    """Exact per-level class counts and Proposition 10's closed form beside them."""

    levels: list[list[int]]
    prop10: list[list[int]] | None
    prop10_note: str
    limits: list[float]

    @property
    def prop10_agrees(self) -> list[bool] | None:
        if self.prop10 is None:
            return None
        return [r == p[: len(r)] and not any(p[len(r):]) for r, p in zip(self.levels, self.prop10)]


def compute_counts(orbit: Orbit, level: int) -> Counts:
    levels = counts_table(orbit, level)
    ok, note = prop10_applies(orbit)
    prop = [prop10_counts(orbit, m) for m in range(level + 1)] if ok else None
    return Counts(levels, prop, note, limit_fractions(orbit))


def require_level(level) -> int:
    """``level`` as a Python int, or a clear error unless it is a whole number >= 0."""
    try:
        value = None if isinstance(level, bool) else operator.index(level)
    except TypeError:
        value = None
    if value is None or value < 0:
        raise InvalidInputError(f"The refinement level must be a whole number >= 0, got {level!r}.")
    return value
