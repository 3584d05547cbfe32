"""``fourtle analyze``: the exact analysis of one triangle as tables or JSON."""

from __future__ import annotations

import argparse
import sys

from ..core.analysis import Analysis, analyze
from ..core.limits import MAX_COUNT_LEVEL
from ._common import (add_level_argument, add_triangle_arguments, check_count, level_from_args, plural,
                      triangle_from_args, whole)

HELP = "print the orbit, the paper's bounds against the exact values, and the per-level counts"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True, mesh=True)
    add_level_argument(p, maximum=MAX_COUNT_LEVEL)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print the whole analysis as JSON")
    fmt.add_argument("--csv", choices=["bounds", "counts", "classes", "elements", "shapes", "histogram"],
                     help="print one table as CSV (elements, shapes, histogram: with --mesh)")
    from .mesh_report import add_mesh_arguments

    add_mesh_arguments(p)
    p.add_argument("--max-rows", type=whole, default=60, metavar="N",
                   help="longest table printed in full (default 60; 0 for no limit)")


def run(args: argparse.Namespace) -> int:
    from .mesh_report import check_mesh_options, run_mesh

    if check_mesh_options(args):
        return run_mesh(args)
    max_rows = check_count(args.max_rows, "--max-rows", 0, 10**9)
    level = level_from_args(args)
    a = analyze(triangle_from_args(args), level)
    # the whole answer is built in memory and written once: an error never leaves half a
    # JSON document or table on stdout
    if args.json:
        from ..io.tables import analysis_json

        text = analysis_json(a)
    elif args.csv:
        from ..io.tables import table_csv

        text = table_csv(a, args.csv)
    else:
        text = format_text(a, max_rows)
    sys.stdout.write(text)
    return 0


def _rows(n: int, max_rows: int) -> tuple[list[int], int, int]:
    """Indices to print of ``n`` rows, how many rows are left out, and after how many printed
    rows the "… more" line goes.  The head and up to 5 tail rows are kept; ``max_rows`` rows are
    printed in all (0: every row)."""
    if max_rows <= 0 or n <= max_rows:
        return list(range(n)), 0, n
    tail = min(5, max_rows // 2)
    head = max_rows - tail
    return list(range(head)) + list(range(n - tail, n)), n - max_rows, head


def _table(header: list[str], rows: list[list[str]], right: set[int] | None = None) -> list[str]:
    right = set(range(len(header))) if right is None else right
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]

    def fmt(cells):
        return "  ".join(c.rjust(w[i]) if i in right else c.ljust(w[i]) for i, c in enumerate(cells)).rstrip()

    return [fmt(header), "  ".join("-" * x for x in w)] + [fmt(r) for r in rows]


def _num(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def format_text(a: Analysis, max_rows: int = 60) -> str:
    t = a.triangle
    g, b, al = t.angles_deg
    out = []
    out.append(f"Triangle {t.name or ''}".rstrip())
    out.append("  vertices  " + "  ".join(f"({x:.6g}, {y:.6g})" for x, y in t.vertices))
    out.append(f"  angles    γ₀ = {g:.3f}°  β₀ = {b:.3f}°  α₀ = {al:.3f}°  "
               f"({'obtuse' if t.obtuse else 'right' if t.right else 'acute'})")
    cyc = " ⇄ ".join(f"t{j}" for j in range(a.cycle_start, a.K))
    out.append(f"  K = {a.K} dissimilar {'triangle' if a.K == 1 else 'triangles'}; first non-obtuse N = {a.first_nonobtuse}; "
               f"ends in {cyc}" + (" (fixed)" if a.K - a.cycle_start == 1 else ""))
    out.append(f"  ending case ({a.ending_case}) of Diagram 2: {a.orbit.ending_text}")
    out.append("")
    out.append("Sequence of dissimilar triangles (cf. Table 2)")
    idx, left, at = _rows(a.K, max_rows)
    rows = []
    for n in idx:
        c = a.classes[n]
        kind = "obtuse" if c.obtuse else "right" if c.right else "acute"
        rows.append([str(n), *(f"{x:.3f}" for x in c.angles_deg), kind])
    rows.append([str(a.K), *(f"{x:.3f}" for x in a.classes[a.cycle_start].angles_deg), f"= t{a.cycle_start}"])
    lines = _table(["n", "γ_n", "β_n", "α_n", ""], rows, right={0, 1, 2, 3})
    if left:
        lines.insert(2 + at, f"  … {plural(left, 'more row')} (--max-rows 0 prints all)")
    out += ["  " + x for x in lines]
    out.append("")
    out.append("Bounds on the number of dissimilar triangles (cf. Table 3)")
    keys = ["ri_bound", "improved_bound", "lower_bound", "quasi_exact_bound", "exact_procedure"]
    rows = [[a.bounds[k].title, _num(a.bounds[k].value), _mark(a.bounds[k])] for k in keys]
    rows.append(["# of dissimilar triangles (exact)", str(a.K), ""])
    out += ["  " + x for x in _table(["", "value", "holds"], rows, right={1})]
    out.append("")
    out.append("Every published claim (SPEC §4): the paper's formula against the exact value")
    rows = []
    for k, bd in a.bounds.items():
        rows.append([k, bd.claim, _num(bd.value), _num(bd.observed), _mark(bd) + ("" if bd.exact else " ≈"),
                     "yes" if bd.hypothesis_met else "no", bd.ref])
    out += ["  " + x for x in _table(["key", "claim", "paper", "exact", "holds", "hyp. met", "ref"], rows,
                                     right={2, 3})]
    out.append("  ≈: decided in floating point (the formula compares ratios of angles); all else exactly")
    out += [f"  {k}: {bd.note}" for k, bd in a.bounds.items() if bd.note]
    out.append("")
    out.append(f"Triangles of each class per refinement level (level {a.level}: {_total(a.level)})")
    levels = a.counts.levels
    shown = len(levels) - 1  # the highest level in the table (the core stops it at MAX_TABLE_LEVEL)
    ncols = min(a.K, shown + 1)
    cols = list(range(ncols)) if ncols <= 12 else list(range(10)) + [ncols - 2, ncols - 1]
    header = ["m"] + [f"t{j}" for j in cols]
    agrees = a.counts.prop10_agrees
    if agrees is not None:
        header.append("eq. (4)")
    rows = []
    midx, mleft, mat = _rows(shown + 1, max_rows)
    for m in midx:
        row = levels[m]
        cells = [str(m)] + [str(row[j]) if j < len(row) else "" for j in cols]
        if agrees is not None:
            cells.append("agrees" if agrees[m] else "DIFFERS")
        rows.append(cells)
    lines = _table(header, rows)
    if mleft:
        lines.insert(2 + mat, f"  … {plural(mleft, 'more level')}")
    out += ["  " + x for x in lines]
    if ncols > 12:
        out.append(f"  (columns t10 … t{ncols - 3} left out; --json has them all)")
    at_level = getattr(a.counts, "at_level", None)
    if shown < a.level and at_level is not None:
        out.append(f"  (the table stops at level {shown:,}; the counts at level {a.level:,} follow)")
        out.append(f"  level {a.level:,}, exact:")
        out += [f"    t{j} = {n}" for j, n in enumerate(at_level)]
    out.append(f"  Proposition 10: {a.counts.prop10_note}")
    lim = a.counts.limits
    out.append("  Corollary 11 limits of t_j/4^m: " + ", ".join(
        f"t{j} → {lim[j]:g}" for j in range(a.K) if lim[j]) + "; every other class → 0")
    out.append("")
    return "\n".join(out)


def _total(level: int) -> str:
    """How many triangles level ``level`` has: 4^level in full when short, else its size."""
    if level <= 100:
        return plural(4**level, "triangle")
    return f"4^{level:,} ≈ 10^{level * 0.6020599913:,.1f} triangles"


def _mark(b) -> str:
    return "✓" if b.holds else "✗"
