"""Table 2 of the paper for any triangle: the sequence of dissimilar triangles, one row per class.

A row holds what the paper prints (``n``, ``γₙ``, ``βₙ``, ``αₙ``) and what the rest of the paper
reads off it: whether ``tₙ`` is obtuse, right or acute, ``φₙ = cos βₙ sin γₙ / sin αₙ`` (the number
of pieces of Lemma 6, exactly the rational ``(a + c − b) / 2c`` of the squared edges) and the run
of the strip construction (Remark 7) the class belongs to.  For the paper's test triangles the
printed rows are kept beside the computed ones (:func:`printed_table2`), so a reader can compare.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from importlib import resources
from typing import Sequence

from . import exact
from .orbit import Orbit


@dataclass(frozen=True)
class SequenceRow:
    """Row ``n`` of Table 2: class ``tₙ`` of the orbit."""

    n: int
    angles_deg: tuple[float, float, float]  # (γ, β, α)
    kind: str  # "obtuse", "right" or "acute"
    phi: Fraction  # cos β sin γ / sin α, exact
    run: int  # strip-construction run (Remark 7), 0 for the first
    in_cycle: bool  # whether tₙ is one of the classes the orbit ends cycling through

    @property
    def phi_float(self) -> float:
        return float(self.phi)


def phi(t: exact.Triple) -> Fraction:
    """``φ = cos β sin γ / sin α = (a + c − b) / 2c`` for sorted squared edges ``a ≥ b ≥ c``.

    By the law of sines ``sin γ / sin α = r1 / r3`` and ``cos β = (a + c − b) / (2 r1 r3)``.
    """
    a, b, c = t
    return Fraction(a + c - b, 2 * c)


def run_indices(triples: Sequence[exact.Triple]) -> list[int]:
    """The strip-construction run of each class: a new run starts after a class whose shortest
    edge differs from its parent's (the pattern turns, Remark 7 and Fig. 5).

    The triples of one orbit all have the same area (SPEC §2), so their shortest edges compare
    exactly.
    """
    runs = [0] if triples else []
    for k in range(1, len(triples)):
        turned = k >= 2 and triples[k - 1][2] != triples[k - 2][2]
        runs.append(runs[-1] + (1 if turned else 0))
    return runs


def kind(t: exact.Triple) -> str:
    if exact.is_obtuse(t):
        return "obtuse"
    return "right" if exact.is_right(t) else "acute"


def sequence_rows(orbit: Orbit) -> tuple[SequenceRow, ...]:
    """Table 2 for this orbit: one row per class ``t₀ … t_{K−1}``."""
    triples = orbit.triples
    runs = run_indices(triples)
    return tuple(
        SequenceRow(c.index, c.angles_deg, kind(c.squared_edges), phi(c.squared_edges), runs[c.index],
                    c.index >= orbit.cycle_start)
        for c in orbit.classes
    )


def angle_decimals(rows: Sequence[SequenceRow], minimum: int = 3, maximum: int = 15) -> int:
    """The fewest decimals (at least ``minimum``) at which distinct classes never print alike.

    Two classes are distinct exactly when their triples differ, but their angles can agree to
    many decimals (late rows of an ill-conditioned orbit); a table must not show them equal.
    Classes whose floating-point angles are identical (an obtuse and an acute class a hair from
    90°) cannot be told apart by decimals; their kind, decided exactly, separates them.
    """
    seen = {tuple(r.angles_deg) for r in rows}
    for d in range(minimum, maximum + 1):
        texts = {tuple(f"{x:.{d}f}" for x in a) for a in seen}
        if len(texts) == len(seen):
            return d
    return maximum


@lru_cache(maxsize=1)
def _printed() -> dict:
    with resources.files("fourtle.resources").joinpath("paper_table2.json").open("r", encoding="utf-8") as f:
        return json.load(f)


def printed_table2(name: str | None) -> tuple[tuple[float, float, float], ...] | None:
    """The rows of Table 2 as the paper prints them for its test triangle ``name`` (T1–T4), else None.

    These are the paper's numbers, shown beside fourtle's for comparison; fourtle never computes
    with them.
    """
    if not name:
        return None
    rows = _printed()["tables"].get(name.upper())
    return None if rows is None else tuple(tuple(float(x) for x in r) for r in rows)


def printed_deviation(rows: Sequence[SequenceRow], printed) -> list[float | None]:
    """Per row, the largest |computed − printed| angle in degrees (None where the paper has no row)."""
    out: list[float | None] = []
    for i, r in enumerate(rows):
        if printed is None or i >= len(printed):
            out.append(None)
        else:
            out.append(max(abs(x - y) for x, y in zip(r.angles_deg, printed[i])))
    return out


def is_finite_row(r: SequenceRow) -> bool:
    return all(math.isfinite(x) for x in r.angles_deg)
