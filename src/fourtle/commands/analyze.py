"""``fourtle analyze``: the exact analysis of one triangle as tables or JSON."""

from __future__ import annotations

import argparse
import json
import sys

from ..core.analysis import Analysis, analyze
from ._common import add_level_argument, add_triangle_arguments, level_from_args, triangle_from_args

HELP = "print the orbit, the paper's bounds against the exact values, and the per-level counts"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True)
    add_level_argument(p)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print the whole analysis as JSON")
    fmt.add_argument("--csv", choices=["bounds", "counts", "classes"],
                     help="print one table as CSV")
    p.add_argument("--max-rows", type=int, default=60, metavar="N",
                   help="longest table printed in full (default 60; 0 for no limit)")


def run(args: argparse.Namespace) -> int:
    a = analyze(triangle_from_args(args), level_from_args(args))
    if args.json:
        json.dump(a.to_json(), sys.stdout, indent=1, ensure_ascii=False)
        sys.stdout.write("\n")
    elif args.csv:
        from ..io.tables import write_csv

        write_csv(a, args.csv, sys.stdout)
    else:
        sys.stdout.write(format_text(a, args.max_rows))
    return 0


def _rows(n: int, max_rows: int) -> tuple[list[int], int]:
    """Indices to print and how many are left out (the head and the tail are kept)."""
    if max_rows <= 0 or n <= max_rows:
        return list(range(n)), 0
    head = max_rows - 5
    return list(range(head)) + list(range(n - 5, n)), n - max_rows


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
    out.append(f"  K = {a.K} dissimilar triangles; first non-obtuse N = {a.first_nonobtuse}; "
               f"ends in {cyc}" + (" (fixed)" if a.K - a.cycle_start == 1 else ""))
    out.append(f"  ending case ({a.ending_case}) of Diagram 2: {a.orbit.ending_text}")
    out.append("")
    out.append("Sequence of dissimilar triangles (cf. Table 2)")
    idx, left = _rows(a.K, max_rows)
    rows = []
    for n in idx:
        c = a.classes[n]
        kind = "obtuse" if c.obtuse else "right" if c.right else "acute"
        rows.append([str(n), *(f"{x:.3f}" for x in c.angles_deg), kind])
    rows.append([str(a.K), *(f"{x:.3f}" for x in a.classes[a.cycle_start].angles_deg), f"= t{a.cycle_start}"])
    lines = _table(["n", "γ_n", "β_n", "α_n", ""], rows, right={0, 1, 2, 3})
    if left:
        lines.insert(2 + len(idx) - 5, f"  … {left} more rows (--max-rows 0 prints all)")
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
    out.append(f"Triangles of each class per refinement level (level {a.level}: {4**a.level:,} triangles)")
    ncols = min(a.K, a.level + 1)
    cols = list(range(ncols)) if ncols <= 12 else list(range(10)) + [ncols - 2, ncols - 1]
    header = ["m"] + [f"t{j}" for j in cols]
    agrees = a.counts.prop10_agrees
    if agrees is not None:
        header.append("eq. (4)")
    rows = []
    midx, mleft = _rows(a.level + 1, max_rows)
    for m in midx:
        row = a.counts.levels[m]
        cells = [str(m)] + [str(row[j]) if j < len(row) else "" for j in cols]
        if agrees is not None:
            cells.append("agrees" if agrees[m] else "DIFFERS")
        rows.append(cells)
    lines = _table(header, rows)
    if mleft:
        lines.insert(2 + len(midx) - 5, f"  … {mleft} more levels")
    out += ["  " + x for x in lines]
    if ncols > 12:
        out.append(f"  (columns t10 … t{ncols - 3} left out; --json has them all)")
    out.append(f"  Proposition 10: {a.counts.prop10_note}")
    lim = a.counts.limits
    out.append("  Corollary 11 limits of t_j/4^m: " + ", ".join(
        f"t{j} → {lim[j]:g}" for j in range(a.K) if lim[j]) + "; every other class → 0")
    out.append("")
    return "\n".join(out)


def _mark(b) -> str:
    return "✓" if b.holds else "✗"
