"""``analyze``: everything the views show about one triangle, in one frozen dataclass."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from . import bounds as _bounds
from .counts import Counts, compute_counts, counts_at
from .errors import InvalidInputError
from .limits import check_level
from .orbit import DEFAULT_MAX_CLASSES, Orbit, TriangleClass, compute_orbit
from .sequence import SequenceRow, sequence_rows
from .shape_space import apex_points
from .strip import Strip, strip_construction
from .triangle import Triangle


@dataclass(frozen=True)
class Analysis:
    """The exact analysis of ``triangle`` with counts up to ``level``.

    ``classes`` are the orbit's similarity classes ``t_0 … t_{K-1}``; ``bounds`` every claim of
    SPEC §4 keyed as there; ``counts`` the exact per-level class counts.
    """

    triangle: Triangle
    level: int
    orbit: Orbit
    bounds: dict[str, _bounds.Bound]
    counts: Counts

    @property
    def classes(self) -> tuple[TriangleClass, ...]:
        return self.orbit.classes

    @property
    def K(self) -> int:
        return self.orbit.K

    @property
    def cycle_start(self) -> int:
        return self.orbit.cycle_start

    @property
    def first_nonobtuse(self) -> int:
        return self.orbit.first_nonobtuse

    @property
    def ending_case(self) -> int:
        return self.orbit.ending_case

    @property
    def counts_at_level(self) -> list[int]:
        """Exact counts of the classes present at ``level`` (``min(level + 1, K)`` of them)."""
        return self.counts.at_level

    @cached_property
    def strip(self) -> Strip:
        return strip_construction(self.orbit)

    @cached_property
    def apexes(self) -> np.ndarray:
        """``(K, 2)`` normalized apexes (SPEC §5), in orbit order."""
        return apex_points(self.orbit)

    @cached_property
    def sequence(self) -> tuple[SequenceRow, ...]:
        """Table 2: one row per class (angles, kind, exact φ, strip run), see :mod:`.sequence`."""
        return sequence_rows(self.orbit)

    def to_json(self) -> dict[str, Any]:
        """The JSON document of DESIGN.md (numbers as JSON numbers, big counts as integers)."""
        return {
            "input": {
                "vertices": [list(v) for v in self.triangle.vertices],
                "angles_deg": list(self.triangle.angles_deg),
                "squared_edges": list(self.triangle.squared_edges),
            },
            "K": self.K,
            "cycle_start": self.cycle_start,
            "first_nonobtuse": self.first_nonobtuse,
            "ending_case": self.ending_case,
            "classes": [
                {"index": c.index, "angles_deg": list(c.angles_deg), "obtuse": c.obtuse,
                 "right": c.right, "squared_edges": list(c.squared_edges)}
                for c in self.classes
            ],
            "bounds": {k: _json_safe(b.to_json()) for k, b in self.bounds.items()},
            "counts": {
                "levels": self.counts.levels,
                "prop10": [[_json_num(x) for x in row] for row in self.counts.prop10]
                if self.counts.prop10 is not None else None,
                "prop10_note": self.counts.prop10_note,
                "limits": self.counts.limits,
                "level": self.counts.level,
                "at_level": self.counts.at_level,
                "prop10_at_level": [_json_num(x) for x in self.counts.prop10_at_level]
                if self.counts.prop10_at_level is not None else None,
            },
        }


def _json_num(x):
    from fractions import Fraction

    return float(x) if isinstance(x, Fraction) else x


def _json_safe(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else _json_num(v)) for k, v in d.items()}


def analyze(triangle: Triangle, level: int = 6, *, max_classes: int = DEFAULT_MAX_CLASSES) -> Analysis:
    """Analyse ``triangle`` exactly: orbit, ending case, every published claim, counts to ``level``.

    The level is checked first (:data:`limits.MAX_COUNT_LEVEL`); the table of every level stops
    at :data:`limits.MAX_TABLE_LEVEL` and the requested level's counts are
    :attr:`Analysis.counts_at_level`.
    """
    level = check_level(level)
    _check_triangle(triangle)
    orbit = compute_orbit(triangle.squared_edges, max_classes)
    return Analysis(triangle, level, orbit, _bounds.evaluate(orbit), compute_counts(orbit, level))


def class_counts(triangle: Triangle, level: int, *, max_classes: int = DEFAULT_MAX_CLASSES) -> list[int]:
    """Exact number of triangles of each class ``t_0 … t_{K-1}`` at ``level`` (Python ints)."""
    level = check_level(level)
    _check_triangle(triangle)
    return counts_at(compute_orbit(triangle.squared_edges, max_classes), level)


def _check_triangle(triangle) -> None:
    if not isinstance(triangle, Triangle):
        raise InvalidInputError(
            f"Expected a Triangle (Triangle.from_vertices, from_angles or from_squared_edges), "
            f"got {type(triangle).__name__}."
        )
