"""The analysis as data for other programs: CSV tables and the JSON document of DESIGN.md.

Counts are written as exact integers however many digits they have (CSV is text, so nothing is
lost); floats with ``repr`` precision, so a reader gets back the very double fourtle computed.
Booleans are ``true``/``false``; a missing value is an empty cell.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import sys
from typing import TYPE_CHECKING, Any, Iterator, TextIO

from ..core.errors import FourtleError, InvalidInputError
from .atomic import atomic_write_text

if TYPE_CHECKING:  # pragma: no cover
    from ..core.analysis import Analysis

TABLES = ("bounds", "counts", "classes")

BOUNDS_COLUMNS = ["key", "title", "claim", "ref", "value", "observed", "holds",
                  "hypothesis", "hypothesis_met", "unit", "note"]


class ExportError(FourtleError):
    """A file could not be written (the message names it and says why)."""


@contextlib.contextmanager
def exact_int_text() -> Iterator[None]:
    """Let ``str()`` of integers of any size work meanwhile: counts above level ~7 100 have more
    than Python's default 4 300 digits (the levels themselves are bounded by core.limits)."""
    get = getattr(sys, "get_int_max_str_digits", None)
    if get is None:  # pragma: no cover - Python without the limit
        yield
        return
    old = get()
    sys.set_int_max_str_digits(0)
    try:
        yield
    finally:
        sys.set_int_max_str_digits(old)


def csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    return str(v)  # ints stay exact, strings as they are


def bounds_rows(a: "Analysis") -> list[list[str]]:
    rows = [BOUNDS_COLUMNS]
    for key, b in a.bounds.items():
        rows.append([csv_cell(x) for x in (key, b.title, b.claim, b.ref, b.value, b.observed, b.holds,
                                        b.hypothesis, b.hypothesis_met, b.unit, b.note)])
    return rows


def counts_rows(a: "Analysis") -> list[list[str]]:
    """One row per level: ``level, total, t0 … t_{K-1}`` (0 for classes not yet present), and
    ``eq4_agrees`` when Proposition 10's closed form applies to this orbit.  Above the table
    limit the rows stop there and one last row holds the requested level (``eq4_agrees`` empty)."""
    K = a.K
    agrees = a.counts.prop10_agrees
    header = ["level", "total"] + [f"t{j}" for j in range(K)]
    if agrees is not None:
        header.append("eq4_agrees")
    rows = [header]
    for m, row in enumerate(a.counts.levels):
        full = list(row) + [0] * (K - len(row))
        cells = [str(m), str(sum(full))] + [str(x) for x in full]
        if agrees is not None:
            cells.append(csv_cell(agrees[m]))
        rows.append(cells)
    # above the table limit (core.limits.MAX_TABLE_LEVEL) the core keeps the rows up to it and
    # the requested level's counts on their own: they are the last row
    at_level = getattr(a.counts, "at_level", None)
    if at_level is not None and len(a.counts.levels) - 1 < a.level:
        full = list(at_level) + [0] * (K - len(at_level))
        cells = [str(a.level), str(sum(full))] + [str(x) for x in full]
        if agrees is not None:
            cells.append("")
        rows.append(cells)
    return rows


def classes_rows(a: "Analysis") -> list[list[str]]:
    """One row per class of the orbit: angles (degrees), kind, exact squared edges, apex."""
    rows = [["index", "gamma_deg", "beta_deg", "alpha_deg", "kind", "obtuse", "right",
             "a", "b", "c", "apex_x", "apex_y", "next"]]
    for c in a.classes:
        kind = "obtuse" if c.obtuse else "right" if c.right else "acute"
        nxt = a.orbit.next_index(c.index)
        rows.append([csv_cell(x) for x in (c.index, *c.angles_deg, kind, c.obtuse, c.right,
                                        *c.squared_edges, *c.apex, nxt)])
    return rows


_ROWS = {"bounds": bounds_rows, "counts": counts_rows, "classes": classes_rows}


def write_csv(analysis: "Analysis", which: str, stream: TextIO) -> None:
    """Write one table (``"bounds"``, ``"counts"`` or ``"classes"``) as CSV to ``stream``."""
    try:
        make = _ROWS[which]
    except (KeyError, TypeError):
        raise InvalidInputError(f"Unknown table {which!r}; choose one of {', '.join(TABLES)}.") from None
    with exact_int_text():
        rows = make(analysis)
    csv.writer(stream, lineterminator="\n").writerows(rows)


def table_csv(analysis: "Analysis", which: str) -> str:
    buf = io.StringIO()
    write_csv(analysis, which, buf)
    return buf.getvalue()


def bounds_csv(analysis: "Analysis") -> str:
    """The bounds table (every published claim against the exact value) as CSV text."""
    return table_csv(analysis, "bounds")


def counts_csv(analysis: "Analysis") -> str:
    """The per-level class counts as CSV text, exact integers."""
    return table_csv(analysis, "counts")


def classes_csv(analysis: "Analysis") -> str:
    return table_csv(analysis, "classes")


def analysis_json(analysis: "Analysis", indent: int | None = 1) -> str:
    """The DESIGN.md JSON document as text: strict JSON (no NaN), big counts as integers."""
    try:
        with exact_int_text():
            return json.dumps(analysis.to_json(), indent=indent, ensure_ascii=False, allow_nan=False) + "\n"
    except ValueError as e:  # a non-finite float slipped through: a bug, but never write bad JSON
        raise ExportError(f"The analysis holds a number JSON cannot represent ({e}).") from None


def write_csv_file(analysis: "Analysis", which: str, path: str | os.PathLike) -> None:
    """Write one CSV table to ``path`` atomically."""
    text = table_csv(analysis, which)
    _write(path, text)


def write_json_file(analysis: "Analysis", path: str | os.PathLike) -> None:
    """Write the analysis JSON to ``path`` atomically (a temporary file, then a rename)."""
    _write(path, analysis_json(analysis))


def _write(path: str | os.PathLike, text: str) -> None:
    try:
        atomic_write_text(path, text)
    except OSError as e:
        raise ExportError(f"Could not write {os.fspath(path)}: {e.strerror or e}.") from None
