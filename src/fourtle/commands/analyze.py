"""``fourtle analyze``: the exact analysis of one triangle as tables or JSON.

With ``--partition P`` other than 4T-LE the analysis is the family's
(:class:`fourtle.core.family.PartitionAnalysis`): the class graph (finite, or the cap said), the
terminal classes, the smallest angle over all and per level, the counts at the level and the limit
shares.  ``--partition 4t-le --json`` is today's document with the family's keys added, so the keys
are the same for every partition.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ..core.limits import MAX_COUNT_LEVEL
from ._common import (add_level_argument, add_partition_argument, add_triangle_arguments, check_count,
                      level_from_args, partition_from_args, partition_given, plural, triangle_from_args, whole)

if TYPE_CHECKING:  # core.analysis imports numpy: `fourtle analyze --help` does not (issue 20 item 8)
    from ..core.analysis import Analysis

#: ``--max-classes`` default of a partition that makes infinitely many classes for almost every
#: triangle (trisection, n-section): the capped search, its claims and JSON stay within seconds
#: (the equilateral under trisection: 10,000 classes in ~1 s and 9 MB of JSON; 100,000 classes,
#: the window's cap, make 630 MB, the classes' exact squared edges having thousands of digits)
INFINITE_MAX_CLASSES = 10_000

HELP = ("print the orbit, the paper's bounds against the exact values, and the per-level counts; "
        "with --partition, the class graph of any longest-edge partition")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True, mesh=True)
    add_level_argument(p, maximum=MAX_COUNT_LEVEL)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print the whole analysis as JSON")
    fmt.add_argument("--csv", choices=["bounds", "counts", "classes", "elements", "shapes", "histogram"],
                     help="print one table as CSV (elements, shapes, histogram: with --mesh)")
    from .mesh_report import add_mesh_arguments

    add_mesh_arguments(p)
    add_partition_argument(p, "; with --mesh, every element's classes under it")
    p.add_argument("--max-classes", type=whole, default=None, metavar="N",
                   help="stop the class search at N classes, said when reached (default 100,000 for "
                        f"bisection and 7t-le, {INFINITE_MAX_CLASSES:,} for trisection and nsection:N, 250,000 "
                        "for 4t-le; with --mesh and --partition, per "
                        "distinct shape, default 20,000, and trisection or n-section shapes are searched to "
                        "--level, at least 6; --level at most 200 there)")
    p.add_argument("--max-rows", type=whole, default=60, metavar="N",
                   help="longest table printed in full (default 60; 0 for no limit)")


def run(args: argparse.Namespace) -> int:
    from .mesh_report import check_mesh_options, run_mesh

    if check_mesh_options(args):
        return run_mesh(args)
    max_rows = check_count(args.max_rows, "--max-rows", 0, 10**9)
    partition = partition_from_args(args)
    max_classes = None if args.max_classes is None else check_count(args.max_classes, "--max-classes", 1, 10**7)
    level = level_from_args(args)
    if not partition.is_4tle:
        from ..core.family import DEFAULT_MAX_CLASSES, analyze_partition

        triangle = triangle_from_args(args)
        if max_classes is None:
            infinite = partition.key == "trisection" or partition.key.startswith("nsection:")
            max_classes = INFINITE_MAX_CLASSES if infinite else DEFAULT_MAX_CLASSES
        fa = analyze_partition(triangle, partition, level, max_classes=max_classes)
        sys.stdout.write(_family_output(fa, args, max_rows))
        return 0
    kw = {} if max_classes is None else {"max_classes": max_classes}
    from ..core.analysis import analyze

    a = analyze(triangle_from_args(args), level, **kw)
    if args.json and partition_given(args):
        from ..io.tables import exact_int_text

        with exact_int_text():
            text = _dumps(four_tle_json(a))
        sys.stdout.write(text)
        return 0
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


def _dumps(d: dict) -> str:
    import json

    from ..io.tables import ExportError

    try:
        return json.dumps(d, indent=1, ensure_ascii=False, allow_nan=False) + "\n"
    except ValueError as e:  # a non-finite float slipped through: a bug, but never write bad JSON
        raise ExportError(f"The analysis holds a number JSON cannot represent ({e}).") from None


def four_tle_json(a: Analysis) -> dict:
    """Today's JSON document of a 4T-LE analysis with the family's keys added (``partition``,
    ``finite``, ``cap``, ``cap_note``, ``graph``, ``terminal``, the angles over all and per level,
    ``classes_by_level``, the limit shares): every old key keeps its value."""
    from ..core.family import MIN_CURVE_LEVELS

    old = a.to_json()
    g = a.graph
    top = max(a.level, MIN_CURVE_LEVELS)
    small, large = four_tle_angles_by_level(a, top)
    terminal = [list(range(a.cycle_start, a.K))]
    d = {"input": old.pop("input"), "partition": "4t-le"}
    d.update(old)
    d.update({
        "finite": True,
        "cap": None,
        "cap_note": None,
        "exact_level": None,
        "graph": [[u, v, k] for u, v, k in g.edges],
        "terminal": terminal,
        "smallest_angle_deg": min(small),
        "largest_angle_deg": max(large),
        "smallest_angle_by_level": small,
        "largest_angle_by_level": large,
        "classes_by_level": [min(m, a.K - 1) + 1 for m in range(top + 1)],
        "limit_area_fractions": [float(x) for x in a.counts.limits],
        "limit_periods": [1],
    })
    return d


def four_tle_angles_by_level(a: Analysis, top: int) -> tuple[list[float], list[float]]:
    """Smallest and largest angle (degrees) over the classes present at levels ``0 … top`` under
    4T-LE: class ``j``'s children are ``j`` and ``j + 1``, so level ``m`` holds ``t0 … t_min(m, K-1)``
    (the same as :func:`fourtle.core.class_graph.angles_by_level` on :attr:`Analysis.graph`, in
    O(K + top) instead of O(K·top))."""
    import math

    ang = a.graph.angles
    small, large = [], []
    lo, hi = math.inf, -math.inf
    for m in range(top + 1):
        if m < a.K:
            lo, hi = min(lo, ang[m][2]), max(hi, ang[m][0])
        small.append(lo)
        large.append(hi)
    return [math.degrees(x) for x in small], [math.degrees(x) for x in large]


# ---------------------------------------------------------------------------- other partitions
def _family_output(fa, args, max_rows: int) -> str:
    if args.json:
        from ..io.tables import analysis_json

        return analysis_json(fa)
    if args.csv:
        return family_csv(fa, args.csv)
    return format_family_text(fa, max_rows)


def family_csv(fa, which: str) -> str:
    """``--csv classes`` or ``counts`` of a partition other than 4T-LE (the bounds are the paper's)."""
    import csv
    import io

    from ..core.errors import InvalidInputError
    from ..io.tables import csv_cell, exact_int_text

    g = fa.graph
    if which == "classes":
        rows = [["index", "gamma_deg", "beta_deg", "alpha_deg", "depth", "a", "b", "c", "children"]]
        for i, t in enumerate(g.triples):
            ch = g.children[i]
            kids = "" if ch is None else " ".join(f"{v}x{k}" for v, k in ch)
            rows.append([csv_cell(x) for x in (i, *fa.angles_deg[i], g.depth[i], *t)] + [kids])
    elif which == "counts":
        rows = [["level", "total"] + [f"t{j}" for j in range(g.K)]]
        for m, row in enumerate(fa.counts_table):
            rows.append([str(m), str(sum(row))] + [str(x) for x in row])
        if len(fa.counts_table) - 1 < fa.shown_level:
            row = fa.counts_at_level
            rows.append([str(fa.shown_level), str(sum(row))] + [str(x) for x in row])
    else:
        raise InvalidInputError(f"--csv {which} is the paper's 4T-LE table; {fa.partition.label} has "
                                "--csv classes or counts (and --json, with its claims).")
    buf = io.StringIO()
    with exact_int_text():
        csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _classes_text(ids, limit: int = 8) -> str:
    ids = list(ids)
    shown = ", ".join(f"t{j}" for j in ids[:limit])
    return shown + (f", … ({len(ids) - limit:,} more)" if len(ids) > limit else "")


def format_family_text(fa, max_rows: int = 60) -> str:
    """The readable summary of a triangle under a partition other than 4T-LE."""
    t = fa.triangle
    p = fa.partition
    g = fa.graph
    gam, bet, alp = t.angles_deg
    out = [f"Triangle {t.name or ''}".rstrip()]
    out.append("  vertices  " + "  ".join(f"({x:.6g}, {y:.6g})" for x, y in t.vertices))
    out.append(f"  angles    γ₀ = {gam:.3f}°  β₀ = {bet:.3f}°  α₀ = {alp:.3f}°  "
               f"({'obtuse' if t.obtuse else 'right' if t.right else 'acute'})")
    se = " : ".join(str(x) for x in t.squared_edges)
    if len(se) <= 120:
        out.append(f"  squared edges  {se}")
    out.append("")
    out.append(f"Partition {p.key}: {p.label}, {p.pieces} pieces, {'conforming' if p.conforming else 'not conforming'}"
               f" ({p.description})")
    if g.finite:
        out.append(f"  {plural(g.K, 'class', 'classes')} (similarity classes); the class graph closed: finitely many")
    else:
        out.append(f"  {plural(g.K, 'class', 'classes')} found, not all: {fa.cap_text}")
    if g.finite:
        parts = []
        for comp in g.terminal:
            per = g.period(comp)
            parts.append("{" + _classes_text(comp) + "}" + (f" (period {per})" if per > 1 else ""))
        out.append(f"  terminal classes (refinement ends in them): {'; '.join(parts[:6])}"
                   + (f"; … {len(parts) - 6} more components" if len(parts) > 6 else ""))
    else:
        out.append("  terminal classes: not known (the graph was capped)")
    # the class shown with the smallest angle: the first of the float minimum (the kernel's exact
    # comparison of smallest angles is of equal-area triples, which a bisection's classes are not)
    alphas = [x[2] for x in g.angles]
    k = alphas.index(min(alphas))
    out.append(f"  smallest angle over every class found: {fa.smallest_angle_deg:.6g}° (class t{k}, depth "
               f"{g.depth[k]}); largest angle {fa.largest_angle_deg:.6g}°"
               + ("" if g.finite else " (of the classes found)"))
    out.append("")
    idx, left, at = _rows(g.K, max_rows)
    rows = []
    for i in idx:
        ch = g.children[i]
        kids = "not searched" if ch is None else " ".join(f"t{v}×{m}" for v, m in ch)
        rows.append([str(i), str(g.depth[i]), *(f"{x:.3f}" for x in fa.angles_deg[i]), kids])
    out.append("Classes (depth: the first level a class appears at; children with multiplicities)")
    lines = _table(["n", "depth", "γ", "β", "α", "children"], rows, right={0, 1, 2, 3, 4})
    if left:
        lines.insert(2 + at, f"  … {plural(left, 'more row')} (--max-rows 0 prints all)")
    out += ["  " + x for x in lines]
    out.append("")
    cl = fa.curve_level
    out.append(f"Per level 0 … {cl:,}: classes present, new classes, smallest and largest angle")
    ang = fa.angles_by_level
    present, new = fa.classes_by_level, fa.new_by_level
    midx, mleft, mat = _rows(cl + 1, max_rows)
    rows = [[str(m), f"{present[m]:,}", f"{new[m]:,}", f"{ang[m][0]:.6g}°", f"{ang[m][1]:.6g}°"] for m in midx]
    lines = _table(["m", "classes", "new", "smallest", "largest"], rows)
    if mleft:
        lines.insert(2 + mat, f"  … {plural(mleft, 'more level')}")
    out += ["  " + x for x in lines]
    if not g.finite and fa.exact_level is not None and cl < max(fa.level, 12):
        out.append(f"  (levels beyond {fa.exact_level:,} need classes past the cap)")
    out.append("")
    m = fa.shown_level
    counts = fa.counts_at_level
    total = sum(counts)
    out.append(f"Triangles of each class at level {m:,} ({_power(p.pieces, m)})"
               + ("" if m == fa.level else f"; level {fa.level:,} needs classes past the cap, so the counts "
                  f"are of level {m:,}, the last exact one"))
    nz = [(j, n) for j, n in enumerate(counts) if n]
    nz.sort(key=lambda x: -x[1])
    limit = min(max_rows, 12) if max_rows > 0 else len(nz)
    for j, n in nz[:limit]:
        out.append(f"  t{j} = {n}" if len(str(n)) <= 60 else f"  t{j} ≈ {n / total:.6g} of {_power(p.pieces, m)}")
    if len(nz) > limit:
        out.append(f"  … {plural(len(nz) - limit, 'more class', 'more classes')} present (--json has them all)")
    out.append(f"  {plural(len(nz), 'class', 'classes')} present at level {m:,}, "
               f"{plural(g.K - len(nz), 'class', 'classes')} not")
    lim = fa.limits
    if lim is None:
        out.append("  limit shares: not known (the graph was capped)")
    else:
        what = "of the triangles" if p.key == "7t-le" else "of the area"
        shares = [(j, x) for j, x in enumerate(lim.fractions) if x]
        shown = ", ".join(f"t{j} → {float(x):.6g}" for j, x in shares[:12])
        more = f", … {len(shares) - 12} more" if len(shares) > 12 else ""
        avg = " (averaged over a period: the shares oscillate)" if lim.periodic else ""
        out.append(f"  limit shares {what}{avg}: {shown}{more}; every other class → 0")
        if p.key == "7t-le":
            out.append("  (7T-LE's children have unequal areas, 5 of 1/9 and 2 of 2/9: these are shares of the "
                       "number of triangles, not of the area)")
    claims = fa.claims
    if claims:
        out.append("")
        out.append(f"Published claims on {p.label}")
        for key, c in claims.items():
            title = getattr(c, "title", key)
            status = getattr(c, "status", None) or ("holds" if getattr(c, "holds", None) else "fails")
            obs = getattr(c, "observed", None)
            val = getattr(c, "value", None)
            nums = "" if val is None and obs is None else f"  (claim {_num(val)}, exact {_num(obs)})"
            out.append(f"  {title}: {status}{nums}")
    out.append("")
    return "\n".join(out)


def _power(base: int, m: int) -> str:
    if m <= 100:
        return plural(base**m, "triangle")
    import math

    return f"{base}^{m:,} ≈ 10^{m * math.log10(base):,.1f} triangles"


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
