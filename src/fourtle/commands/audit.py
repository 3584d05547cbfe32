"""``fourtle audit``: every published claim tested on many random triangles.

With ``--partition NAME`` the claims published on that longest-edge partition (bisection,
trisection, n-section, 4T-LE: :mod:`fourtle.core.family_claims`) are audited over the atlas grid,
random shapes and a few named ones (:mod:`fourtle.core.family_audit`)."""

from __future__ import annotations

import argparse
import json
import sys

from ..core.errors import InvalidInputError
from ._common import add_partition_argument, check_count, plural, whole

# what core.audit.run_audit accepts
MAX_SEED = 2**63 - 1
MAX_CLASSES = 10**7


class _Default(int):
    """An option's default (an int), told apart from the same number typed."""


# the paper audit's default; the audit of a partition has its own (family_audit.DEFAULT_SAMPLES)
_DEFAULT_SAMPLES = _Default(10_000)

HELP = ("test every published claim (SPEC §4) on random triangles and report counterexamples; "
        "with --partition, the claims on that longest-edge partition")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..core import limits as L  # the numbers only: the audits' modules import numpy, this help does not

    p.add_argument("--samples", type=whole, default=_DEFAULT_SAMPLES, metavar="N",
                   help=f"number of random triangles, 1 to {L.AUDIT_MAX_SAMPLES:,} (default 10000; "
                        f"with --partition 0 to {L.FAMILY_AUDIT_MAX_SAMPLES:,}, default {L.FAMILY_AUDIT_DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=whole, default=0, metavar="S", help="random seed, 0 to 2**63-1 (default 0)")
    p.add_argument("--max-classes", type=whole, default=None, metavar="K",
                   help=f"orbits longer than this are not tested, 1 to {MAX_CLASSES:,} "
                        f"(default {L.AUDIT_DEFAULT_MAX_CLASSES}; with --partition: the class cap of each shape's "
                        f"search, default {L.CLAIMS_DEFAULT_MAX_CLASSES})")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    add_partition_argument(p, "; audit: the claims published on that partition over the atlas grid, random and "
                              "named shapes (without --partition: the paper's claims)")
    p.add_argument("--grid", type=whole, default=None, metavar="R",
                   help=f"with --partition: the atlas grid's resolution, 2 to {L.FAMILY_AUDIT_MAX_GRID} (default {L.FAMILY_AUDIT_DEFAULT_GRID})")
    p.add_argument("--levels", type=whole, default=None, metavar="L",
                   help=f"with --partition trisection or nsection:N: levels searched per shape, 1 to "
                        f"{L.FAMILY_AUDIT_MAX_LEVELS} (default {L.FAMILY_AUDIT_DEFAULT_LEVELS['trisection']} for trisection, "
                        f"{L.FAMILY_AUDIT_DEFAULT_LEVELS['nsection']} for n-section)")


def run(args: argparse.Namespace) -> int:
    from ..core import audit

    if getattr(args, "partition", None) is not None:
        return run_partition(args)
    for opt in ("grid", "levels"):
        if getattr(args, opt) is not None:
            raise InvalidInputError(f"--{opt} is an option of the audit of a partition: give --partition too.")
    samples = check_count(int(args.samples), "--samples", 1, audit.MAX_SAMPLES)
    seed = check_count(args.seed, "--seed", 0, MAX_SEED)
    mc = audit.DEFAULT_MAX_CLASSES if args.max_classes is None else args.max_classes
    mc = check_count(mc, "--max-classes", 1, MAX_CLASSES)
    report = audit.run_audit(samples, seed, max_classes=mc, progress=_progress(samples))
    # the whole answer first, then one write: an error never leaves half a report on stdout
    if args.json:
        text = json.dumps(report.to_json(), indent=1, ensure_ascii=False) + "\n"
    else:
        text = format_text(report)
    sys.stdout.write(text)
    return 0


def _progress(samples: int):
    """On a terminal, how far a long audit got, on one line of stderr rewritten in place (and
    erased at the end); in a pipe or a file nothing, so stderr stays clean for scripts."""
    if samples < 200_000 or not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        end = "\r\033[K" if fraction >= 1.0 else ""
        sys.stderr.write(f"\raudit: {fraction:4.0%} of {samples:,} triangles{end}" if not end else end)
        sys.stderr.flush()
    return show


def _table(header: list[str], rows: list[list[str]], left: set[int]) -> list[str]:
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]

    def fmt(cells):
        return "  ".join(c.ljust(w[i]) if i in left else c.rjust(w[i]) for i, c in enumerate(cells)).rstrip()

    return [fmt(header), "  ".join("-" * x for x in w)] + [fmt(r) for r in rows]


def _angles(ce) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in ce.angles_deg) + ")"


def format_text(report) -> str:
    from ..core.audit import KIND_TEXT

    out = [f"Audit of the published claims: {plural(report.samples, 'triangle')}, seed {report.seed}, "
           f"{report.seconds:.1f} s"]
    for kind, n in report.kinds.items():
        out.append(f"  {n:>9,}  {KIND_TEXT[kind]}")
    if report.capped:
        out.append(f"  {plural(report.capped, 'triangle')} with more than {plural(report.max_classes, 'class', 'classes')} "
                   f"{'was' if report.capped == 1 else 'were'} not tested")
    out.append("")
    rows = []
    for key, c in report.claims.items():
        ce = c.counterexample
        rows.append([key, c.ref, f"{c.tested:,}", f"{c.hypothesis_met:,}", f"{c.violations:,}",
                     f"{c.violations_any - c.violations:,}",
                     "—" if ce is None else f"{ce.severity:.4g} {c.unit.split(' ')[0]}",
                     "—" if ce is None else _angles(ce)])
    out += ["  " + x for x in _table(
        ["claim", "ref", "tested", "hyp. met", "violations", "+ outside hyp.", "worst by", "worst counterexample γ, β, α (deg)"],
        rows, left={0, 1, 7})]
    out.append("")
    out.append("  violations: the claim fails with its hypothesis met; + outside hyp.: it also fails where the")
    out.append("  hypothesis does not hold. 'worst by' is how far the worst one is off (classes or degrees).")
    out.append("")
    out.append("Counterexamples (re-checked with exact integers by fourtle.core.orbit and bounds)")
    for key, c in report.claims.items():
        ce = c.counterexample
        if ce is None:
            continue
        v = ", ".join(f"({x:.17g}, {y:.17g})" for x, y in ce.vertices)
        out.append(f"  {key}: K = {ce.K}, paper {_fmt(ce.value)}, exact {_fmt(ce.observed)}; "
                   f"{'confirmed' if ce.confirmed else 'NOT CONFIRMED'} by the exact core "
                   f"({c.confirmed}/{c.checked} of the worst confirmed); {ce.kind}")
        out.append(f"      vertices {v}" + ("" if ce.vertices_exact else "  (rounded; exact squared edges "
                                                                     f"{list(ce.squared_edges)})"))
        kinds = ", ".join(f"{k} {n:,}" for k, n in c.by_kind.items() if n)
        out.append(f"      violations by sample kind: {kinds}")
        if "violations_robust_to_rounding" in c.extra:
            out.append(f"      decided in floating point; {c.extra['violations_robust_to_rounding']:,} of "
                       f"{c.violations:,} violations are far (> 1e-6) from the rounding threshold")
        if "violations_with_upper_line_hypothesis" in c.extra:
            out.append(f"      with the hypothesis of the upper line of eq. (9) also met: "
                       f"{c.extra['violations_with_upper_line_hypothesis']:,} violations")
        if c.extra.get("fails_for_paper_triangles"):
            out.append(f"      also fails for the paper's {', '.join(c.extra['fails_for_paper_triangles'])}")
    dis = {k: c.crosscheck_disagreements for k, c in report.claims.items() if c.crosscheck_disagreements}
    out.append("")
    out.append(f"Cross-check: {report.crosscheck:,} random samples re-evaluated by the scalar exact core: "
               + ("every claim agrees." if not dis else f"DISAGREEMENTS {dis}"))
    out.append("")
    return "\n".join(out)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


# ====================================================================== --partition
def run_partition(args: argparse.Namespace) -> int:
    from ..core import family_audit as fa
    from ..core import family_claims as fc

    p = args.partition
    given = not isinstance(args.samples, _Default)
    samples = check_count(int(args.samples) if given else fa.DEFAULT_SAMPLES, "--samples", 0, fa.MAX_SAMPLES)
    seed = check_count(args.seed, "--seed", 0, MAX_SEED)
    grid = check_count(fa.DEFAULT_GRID if args.grid is None else args.grid, "--grid", 2, fa.MAX_GRID)
    mc = check_count(fc.DEFAULT_MAX_CLASSES if args.max_classes is None else args.max_classes,
                     "--max-classes", 1, MAX_CLASSES)
    levels = None
    if args.levels is not None:
        if fa.default_levels(p) is None:
            raise InvalidInputError(f"--levels caps the infinite partitions (trisection, nsection:N); "
                                    f"{p.label} is capped by --max-classes only.")
        levels = check_count(args.levels, "--levels", 1, fa.MAX_LEVELS)
    report = fa.run_family_audit(p, grid=grid, samples=samples, seed=seed, max_classes=mc, levels=levels,
                                 progress=_family_progress())
    if args.json:
        text = json.dumps(report.to_json(), indent=1, ensure_ascii=False) + "\n"
    else:
        text = format_partition_text(report)
    sys.stdout.write(text)
    return 0


def _family_progress():
    """On a terminal, how far the audit of a partition got (one stderr line rewritten in place,
    erased at the end); in a pipe or a file nothing."""
    if not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        sys.stderr.write("\r\033[K" if fraction >= 1.0 else f"\raudit: {fraction:4.0%} of the shapes")
        sys.stderr.flush()
    return show


def _g(x) -> str:
    """A number as printed in the report: floats to 17 significant digits (they round-trip)."""
    return f"{x:.17g}" if isinstance(x, float) else f"{x:,}" if isinstance(x, int) else str(x)


def _decides(key: str, c: dict) -> str:
    """How a claim's status follows from the printed numbers, in one line."""
    st, v, o = c["status"], c["value"], c["observed"]
    if key in ("alpha_half", "alpha_over_c"):
        rel = "=" if c.get("equality") else "≥" if st in ("holds", "holds so far") else "<" if st == "fails" else "≈"
        how = "exact on the integers" if c["exact"] else f"floats, margin {c['margin']:g} relative"
        return (f"α_min {_g(o)}° {rel} bound {_g(v)}° (ratio {o / v:.9f}; {how}); class {tuple(c['witness'])}")
    if key == "finite_classes":
        return f"{_g(o)} classes" + ("" if st == "holds" else " found, the search was capped")
    if key == "infinite_classes":
        if c.get("exception"):
            return f"the 1:√2:√3 exception: {_g(o)} classes, claimed {v}"
        return f"{_g(o)} classes found" + (", the graph closed" if st == "fails" else " and the search capped")
    per = c["smallest_by_level_deg"]
    return (f"smallest angle level 0 {_g(per[0])}° → level {len(per) - 1} {_g(per[-1])}°"
            f"{' (strictly decreasing)' if c.get('strictly_decreasing') else ''}; class {tuple(c['witness'])}")


def format_partition_text(report) -> str:
    from ..core.family_claims import STATUSES

    if report.note:
        return f"Audit of the published claims on {report.partition.label}: {report.note}.\n"
    src = report.sources
    cap = f"cap {plural(report.max_classes, 'class', 'classes')} per shape"
    if report.levels is not None:
        cap += f" and {plural(report.levels, 'level')} per shape (deeper classes are not searched)"
    out = [f"Audit of the published claims on {report.partition.label}: {plural(len(report.results), 'shape')} "
           f"(grid {report.grid}×{report.grid}: {src['grid']:,}, random: {src['random']:,} of seed {report.seed}, "
           f"named: {src['special']:,}), {cap}, {report.seconds:.1f} s"]
    out.append("")
    rows = []
    for key, c in report.claims.items():
        rows.append([key, c.ref, f"{c.checked:,}"] + [f"{c.by_status[s]:,}" for s in STATUSES])
    out += ["  " + x for x in _table(["claim", "ref", "checked", *STATUSES], rows, left={0, 1})]
    out.append("")
    out.append("  holds: decided for the whole class graph; holds so far: for every class found, the search capped;")
    out.append("  not decided: a capped search cannot decide it; too close to call: a float bound within its margin.")
    out.append("")
    out.append("Worst cases (exact squared edges of the shape; the observed value is of the class shown)")
    for key, c in report.claims.items():
        out.append(f"  {key}: {c.claim}")
        for n, i in enumerate(c.worst, 1):
            r = report.results[i]
            row = r.to_json()["claims"][key]
            x, y = r.shape.apex
            out.append(f"    {n}. {row['status']}: {_decides(key, row)}")
            out.append(f"       shape {r.shape.t0} apex ({x:.6g}, {y:.6g}), {r.shape.source}; "
                       + (f"search stopped: {r.cap}" if r.cap else f"closed with {plural(r.classes, 'class', 'classes')}"))
    if report.by_level:
        out.append("")
        out.append(f"Smallest angle per level over the {len(report.results):,} shapes (n ≥ 4 degenerates)")
        rows = [[str(d["level"]), _g(d["min_deg"]), f"{d['max_ratio_to_alpha0']:.6g}", f"{d['shapes_falling']:,}"]
                for d in report.by_level]
        out += ["  " + x for x in _table(["level", "min angle (deg)", "max α_level/α₀", "shapes falling"], rows, left=set())]
        out.append("  shapes falling: whose smallest angle at that level is below every earlier level's (exact)")
    out.append("")
    return "\n".join(out)
